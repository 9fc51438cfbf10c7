//! Direct illumination: emitted radiance seen by the camera plus one bounce of light,
//! `L(x, wo) = Le(x, wo) + integral over the sphere of f(x, wi, wo) Le(y(x, wi), -wi) |cos theta_i| dwi`
//! with the diffuse BSDF `f = albedo / pi` (lecture "Monte Carlo Integration II", slides 52-56;
//! PBRT 4th ed. §13.4; Mitsuba 3's `direct` integrator). Strategies for the integral, one sample each:
//! - uniform hemisphere: `p(w) = 1 / (2 pi)`;
//! - cosine hemisphere (= BSDF sampling for a diffuse surface): `p(w) = cos(theta) / pi`;
//! - light-source sampling: a point on an emitter, density converted to solid angle by
//!   `dw = cos(theta_y) dA / r^2` (see [`crate::render::world`]), with a shadow ray;
//! - multiple importance sampling (Veach and Guibas 1995; PBRT §2.2.3): one light sample and one
//!   cosine-hemisphere sample, weighted by the balance heuristic `w_a = p_a / (p_a + p_b)` or the
//!   power heuristic `w_a = p_a^2 / (p_a^2 + p_b^2)` (Mitsuba's choice).
//!
//! Hemisphere samples that escape the scene see the constant environment, if any.

use super::{DirectStrategy, Heuristic};
use crate::math::{FRAC_1_PI, INV_2PI};
use crate::render::bvh::Ray;
use crate::render::planted::Planted;
use crate::render::world::{Shading, Surface, World};
use crate::sampler::Sampler;
use crate::warp;
use glam::DVec3;

#[inline(always)]
fn weight(h: Heuristic, a: f64, b: f64) -> f64 {
    match h {
        Heuristic::Balance => a / (a + b),
        Heuristic::Power => {
            let (a2, b2) = (a * a, b * b);
            a2 / (a2 + b2)
        }
    }
}

/// Light arriving at `s` from direction `wi` (a traced ray): the front-side emission of the
/// surface it hits, or the environment. Also returns the light-sampling density of that direction.
#[inline(always)]
fn trace_light(world: &World, s: &Surface, wi: DVec3, rays: &mut u64) -> (DVec3, f64) {
    match world.intersect_emitter(&World::spawn(s, wi, f64::INFINITY), rays) {
        Ok(h) => {
            let le = world.emitted(&h, -wi);
            if le == DVec3::ZERO {
                (le, 0.0)
            } else {
                (le, world.light_pdf_surface(s.p, wi, &h))
            }
        }
        Err(true) => (DVec3::ZERO, 0.0),
        Err(false) => (world.environment(), world.light_pdf_environment()),
    }
}

/// Light-sampling estimate (unweighted contribution and its two densities).
#[inline(always)]
fn light_sample<S: Sampler>(
    world: &World,
    s: &Surface,
    sh: &Shading,
    sampler: &mut S,
    rays: &mut u64,
) -> Option<(DVec3, f64, f64)> {
    let u_sel = sampler.next_1d();
    let u = sampler.next_2d();
    let ls = world.sample_light(s.p, u_sel, u)?;
    let cos = sh.frame.n.dot(ls.wi);
    if !(cos > 0.0 && ls.pdf > 0.0) {
        return None;
    }
    let ray = if ls.infinite {
        World::spawn(s, ls.wi, f64::INFINITY)
    } else {
        World::shadow_ray(s, ls.y)
    };
    *rays += 1;
    if world.occluded(&ray) {
        return None;
    }
    let f = World::bsdf(sh, ls.wi);
    Some((f * ls.radiance * cos, ls.pdf, cos * FRAC_1_PI))
}

/// One direct-lighting estimate for the camera ray `ray`; counts traced rays in `rays`.
#[inline(always)]
pub fn sample<S: Sampler>(
    world: &World,
    strategy: DirectStrategy,
    ray: &Ray,
    sampler: &mut S,
    rays: &mut u64,
) -> DVec3 {
    *rays += 1;
    let Some(s) = world.intersect(ray) else {
        return world.environment();
    };
    let wo = -ray.d;
    let mut l = world.emitted(&s, wo);
    let Some(sh) = world.shading(&s, wo) else {
        return l;
    };
    match strategy {
        DirectStrategy::Uniform | DirectStrategy::Cosine => {
            let u = sampler.next_2d();
            let (local, pdf) = if strategy == DirectStrategy::Uniform {
                (warp::square_to_uniform_hemisphere(u), INV_2PI)
            } else {
                let w = warp::square_to_cosine_hemisphere(u);
                (w, warp::square_to_cosine_hemisphere_pdf(w))
            };
            if local.z > 0.0 && pdf > 0.0 {
                let wi = sh.frame.to_world(local);
                let (li, _) = trace_light(world, &s, wi, rays);
                l += sh.albedo * FRAC_1_PI * li * (local.z / pdf);
            }
        }
        DirectStrategy::Light => {
            if let Some((c, pdf, _)) = light_sample(world, &s, &sh, sampler, rays) {
                l += c / pdf;
            }
        }
        DirectStrategy::Mis(h) => {
            // The planted MIS bug weighs the light sample by the balance heuristic and the BSDF
            // sample by the power heuristic, so the weights no longer sum to one.
            let planted = world.planted == Some(Planted::MisWeights);
            let (hl, hb) = if planted {
                (Heuristic::Balance, Heuristic::Power)
            } else {
                (h, h)
            };
            if let Some((c, pdf_l, pdf_b)) = light_sample(world, &s, &sh, sampler, rays) {
                l += c * (weight(hl, pdf_l, pdf_b) / pdf_l);
            }
            let local = warp::square_to_cosine_hemisphere(sampler.next_2d());
            let pdf_b = warp::square_to_cosine_hemisphere_pdf(local);
            if local.z > 0.0 && pdf_b > 0.0 {
                let wi = sh.frame.to_world(local);
                let (li, pdf_l) = trace_light(world, &s, wi, rays);
                if li != DVec3::ZERO {
                    // f cos / p = albedo for cosine sampling of a diffuse BSDF.
                    l += sh.albedo * li * weight(hb, pdf_b, pdf_l);
                }
            }
        }
    }
    l
}
