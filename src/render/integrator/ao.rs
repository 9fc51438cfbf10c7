//! Ambient occlusion (lecture "Monte Carlo Integration II", slides 48-51).
//!
//! At the first surface point `x` seen through the pixel, with unit normal `n`,
//! `AO(x) = (1 / pi) * integral over the hemisphere of V(x, x + alpha w) cos(theta) dw`,
//! where `V = 1` if nothing is hit within distance `alpha` (unbounded alpha allowed) and `cos(theta) =
//! n . w`. The 1/pi makes a fully open hemisphere give exactly 1. One direction per camera sample:
//! - uniform: `w` uniform on the hemisphere, `p(w) = 1 / (2 pi)`, estimate `2 V cos(theta)`;
//! - cosine: `w` by Malley's method, `p(w) = cos(theta) / pi`, estimate `V` (zero variance where the
//!   hemisphere is open).
//!
//! Which normal: AO is a property of the surface point and of the side of the surface the camera
//! sees, never of the view direction. The side is the geometric one (`ng` turned toward the
//! viewer); `n` is the shading normal `ns` turned to that side (`ns` if `ns . ng_seen >= 0`, else
//! `-ns`). So AO is two-sided and ignores materials. Turning `ns` toward the viewer instead (the
//! rule before, and Mitsuba's `twosided` BSDF) flips it into the surface at grazing views where
//! `ng . wo > 0 > ns . wo`: the hemisphere then lies mostly below the surface and the AO of one
//! point changed with the viewer (`tests/render/ao_shading.rs`; on the AO-detail tile it moved
//! 0.14 % of the camera samples; `experiments/scenes/ao-detail/README.md`). Directions about `n`
//! that go below the geometric surface (`ng_seen . w < 0`, possible when `ns != ng`) are traced
//! like any other: the ray starts on the far side of the surface and `V` is what it meets there,
//! as in Mitsuba. A camera ray that hits nothing scores 1 (an open sky).
//!
//! With unbounded alpha, a white (reflectance 1) diffuse scene and a constant environment of
//! radiance 1, this equals the radiance Mitsuba's `direct` integrator computes with BSDF sampling
//! (`L = integral of (1 / pi) * 1 * V cos dw`) wherever the camera sees the front of the shading
//! frame. Where `ns . wo <= 0` Mitsuba's one-sided diffuse BSDF returns 0 (its `cos_theta_i > 0`
//! test), which is not AO: references of meshes with vertex normals differ there
//! (`scripts/mitsuba_reference.py` renders AO with its own integrator for that reason).

use super::AoStrategy;
use crate::math::{FRAC_1_PI, Frame};
use crate::render::world::World;
use crate::sampler::Sampler;
use crate::warp;
use glam::DVec3;

/// One AO estimate for the camera ray `ray`; counts traced rays in `rays`.
#[inline(always)]
pub fn sample<S: Sampler>(
    world: &World,
    strategy: AoStrategy,
    alpha: f64,
    ray: &crate::render::bvh::Ray,
    sampler: &mut S,
    rays: &mut u64,
) -> DVec3 {
    *rays += 1;
    let Some(s) = world.intersect(ray) else {
        return DVec3::ONE;
    };
    let wo = -ray.d;
    // The side seen is geometric; the shading normal of that side (see the module docs).
    let side = if s.ng.dot(wo) >= 0.0 { s.ng } else { -s.ng };
    let n = if s.ns.dot(side) >= 0.0 { s.ns } else { -s.ns };
    let frame = Frame::from_z(n);
    let u = sampler.next_2d();
    let (local, pdf) = match strategy {
        AoStrategy::Uniform => {
            let w = warp::square_to_uniform_hemisphere(u);
            (w, warp::square_to_uniform_hemisphere_pdf(w))
        }
        AoStrategy::Cosine => {
            let w = warp::square_to_cosine_hemisphere(u);
            (w, warp::square_to_cosine_hemisphere_pdf(w))
        }
    };
    let cos = local.z;
    if !(cos > 0.0 && pdf > 0.0) {
        return DVec3::ZERO;
    }
    let w = frame.to_world(local);
    *rays += 1;
    if world.occluded(&World::spawn(&s, w, alpha)) {
        return DVec3::ZERO;
    }
    DVec3::splat(cos * FRAC_1_PI / pdf)
}
