//! The renderable form of a scene: flat primitive arrays, materials, emitters with their sampling
//! distributions, the camera, and the BVH.
//!
//! This file is long because the world's construction, its intersection queries and its light
//! sampling share the flat arrays and conventions stated below; split apart, each piece would
//! have to restate them.
//!
//! Geometry conventions (Mitsuba 3): the geometric normal of a triangle is `(v1 - v0) x (v2 - v0)`
//! normalised; the shading normal interpolates the vertex normals (or is the geometric one); a
//! one-sided diffuse surface is black where the outgoing direction is behind the shading normal;
//! area emitters emit only on the side the shading normal points to.
//!
//! Light sampling (PBRT 4th ed. §12.2; lecture "Sampling a light source", slides 53-54): an emitter
//! is chosen uniformly; on a mesh a point `y` is chosen uniformly by area (a triangle with
//! probability proportional to its area, then uniform barycentrics), density `1 / A` per unit area,
//! converted to solid angle at the shading point `x` by the Jacobian `dA / dw = r^2 / |cos theta_y|`
//! (`r = |y - x|`, `theta_y` between the light's geometric normal and `x - y`):
//! `p_w = r^2 / (A |cos theta_y|)`. A sphere seen from outside is sampled uniformly in the cone of
//! directions it subtends (`p_w = 1 / (2 pi (1 - cos theta_max))`, PBRT §6.2.4); the constant
//! environment uniformly on the sphere (`1 / (4 pi)`).

use super::RenderError;
use super::bvh::{Accel, Hit, Ray};
use super::camera::Camera;
use super::mesh::TriMesh;
use super::planted::Planted;
use super::scene::{Bsdf, Geometry, SceneDesc};
use crate::math::{FRAC_1_PI, Frame, INV_4PI, TAU};
use crate::warp;
use glam::{DVec2, DVec3};
use std::time::Duration;

/// Relative ray offset: secondary rays start `RAY_EPS (1 + max |p_i|)` off the surface along the
/// geometric normal, which keeps them clear of f32 round-off in the BVH's triangle test.
pub const RAY_EPS: f64 = 1e-4;

/// Scenes with at most this many emissive primitives test them directly in
/// [`World::intersect_emitter`].
pub const SMALL_EMITTER_SET: usize = 64;

#[derive(Debug, Clone)]
struct TriData {
    p0: DVec3,
    e1: DVec3,
    e2: DVec3,
    ng: DVec3,
    /// Index into `tri_normals`, or `u32::MAX` for flat shading.
    normals: u32,
    shape: u32,
}

#[derive(Debug, Clone, Copy)]
struct SphereData {
    center: DVec3,
    radius: f64,
    shape: u32,
}

#[derive(Debug, Clone, Copy)]
struct ShapeInfo {
    bsdf: Bsdf,
    emitter: u32,
}

/// An emitter and what sampling it needs.
#[derive(Debug, Clone)]
pub enum Emitter {
    /// A triangle mesh with uniform radiance on its front side.
    Mesh {
        /// Radiance.
        radiance: DVec3,
        /// Global triangle indices.
        tris: Vec<u32>,
        /// Cumulative area fractions (last = 1).
        cdf: Vec<f64>,
        /// Total area.
        area: f64,
    },
    /// A sphere emitting outward.
    Sphere {
        /// Radiance.
        radiance: DVec3,
        /// Centre.
        center: DVec3,
        /// Radius.
        radius: f64,
    },
    /// Constant environment radiance from every direction.
    Constant {
        /// Radiance.
        radiance: DVec3,
    },
}

/// A surface point hit by a ray.
#[derive(Debug, Clone, Copy)]
pub struct Surface {
    /// Position (recomputed in f64 from the primitive).
    pub p: DVec3,
    /// Unit geometric normal.
    pub ng: DVec3,
    /// Unit shading normal.
    pub ns: DVec3,
    /// Shape index.
    pub shape: u32,
    /// Distance from the ray origin.
    pub t: f64,
}

/// A direction sampled toward an emitter.
#[derive(Debug, Clone, Copy)]
pub struct LightSample {
    /// Unit direction from the shading point toward the light.
    pub wi: DVec3,
    /// The sampled point on the light (unused for the environment).
    pub y: DVec3,
    /// Whether the light is at infinity (the environment).
    pub infinite: bool,
    /// Radiance arriving along `-wi` if unoccluded.
    pub radiance: DVec3,
    /// Density of `wi` per unit solid angle, including the choice of emitter.
    pub pdf: f64,
}

/// BSDF frame at a surface point, seen from direction `wo`.
#[derive(Debug, Clone, Copy)]
pub struct Shading {
    /// Frame whose `n` is the shading normal turned to the side of `wo`.
    pub frame: Frame,
    /// Diffuse albedo on that side.
    pub albedo: DVec3,
}

/// A scene ready to render.
pub struct World {
    tris: Vec<TriData>,
    tri_normals: Vec<[DVec3; 3]>,
    spheres: Vec<SphereData>,
    shapes: Vec<ShapeInfo>,
    /// Emitters (area and environment).
    pub emitters: Vec<Emitter>,
    env: Option<DVec3>,
    accel: Accel,
    /// Primitive indices of all emitters, if there are at most [`SMALL_EMITTER_SET`].
    emitter_prims: Option<Vec<u32>>,
    /// The camera.
    pub camera: Camera,
    /// BVH build time.
    pub bvh_build_time: Duration,
    /// Zero-area triangles dropped while loading.
    pub dropped_degenerate: usize,
    /// The planted bug, if any (never by [`World::new`]).
    pub planted: Option<Planted>,
}

impl World {
    /// Flatten a parsed scene and build its BVH.
    pub fn new(desc: &SceneDesc) -> World {
        World::with_planted(desc, None)
    }

    /// [`World::new`] with a planted bug ([`Planted`]; `None` is the correct renderer).
    pub fn with_planted(desc: &SceneDesc, planted: Option<Planted>) -> World {
        let mut tris = Vec::new();
        let mut tri_normals = Vec::new();
        let mut spheres = Vec::new();
        let mut shapes = Vec::new();
        let mut emitters = Vec::new();
        let mut dropped = 0;
        for (si, s) in desc.shapes.iter().enumerate() {
            let emitter = if s.emitter.is_some() {
                emitters.len() as u32
            } else {
                u32::MAX
            };
            shapes.push(ShapeInfo {
                bsdf: s.bsdf,
                emitter,
            });
            match &s.geometry {
                Geometry::Mesh(m) => {
                    dropped += m.dropped_degenerate;
                    let e = push_mesh(m, si as u32, s.emitter, &mut tris, &mut tri_normals);
                    emitters.extend(e);
                }
                Geometry::Sphere { center, radius } => {
                    spheres.push(SphereData {
                        center: *center,
                        radius: *radius,
                        shape: si as u32,
                    });
                    if let Some(radiance) = s.emitter {
                        emitters.push(Emitter::Sphere {
                            radiance,
                            center: *center,
                            radius: *radius,
                        });
                    }
                }
            }
        }
        if let Some(radiance) = desc.environment {
            emitters.push(Emitter::Constant { radiance });
        }
        let mut verts: Vec<[DVec3; 3]> = tris
            .iter()
            .map(|t| [t.p0, t.p0 + t.e1, t.p0 + t.e2])
            .collect();
        if planted == Some(Planted::BvhDrop) {
            let area = |t: &TriData| t.e1.cross(t.e2).length();
            let lit = |t: &TriData| shapes[t.shape as usize].emitter != u32::MAX;
            if let Some((k, t)) = tris
                .iter()
                .enumerate()
                .filter(|(_, t)| !lit(t))
                .max_by(|a, b| area(a.1).total_cmp(&area(b.1)))
            {
                verts[k] = [t.p0; 3];
            }
        }
        let sph: Vec<(DVec3, f64)> = spheres.iter().map(|s| (s.center, s.radius)).collect();
        let (accel, bvh_build_time) = Accel::build(&verts, &sph);
        let nt = tris.len() as u32;
        let emissive = |shape: u32| shapes[shape as usize].emitter != u32::MAX;
        let list: Vec<u32> = (0..nt)
            .filter(|&i| emissive(tris[i as usize].shape))
            .chain(
                (0..spheres.len() as u32)
                    .filter(|&i| emissive(spheres[i as usize].shape))
                    .map(|i| nt + i),
            )
            .collect();
        let emitter_prims = (list.len() <= SMALL_EMITTER_SET).then_some(list);
        World {
            tris,
            tri_normals,
            spheres,
            shapes,
            emitters,
            env: desc.environment,
            accel,
            emitter_prims,
            camera: Camera::new(&desc.camera, &desc.film),
            bvh_build_time,
            dropped_degenerate: dropped,
            planted,
        }
    }

    /// Error unless the scene has at least one emitter (the `direct` integrator needs one).
    pub fn require_emitter(&self, file: &std::path::Path) -> Result<(), RenderError> {
        if self.emitters.is_empty() {
            return Err(RenderError::file(
                file,
                "the scene has no emitter: the direct integrator needs an <emitter type=\"area\"> inside a shape or an <emitter type=\"constant\">",
            ));
        }
        Ok(())
    }

    /// Number of primitives (triangles + spheres).
    pub fn primitive_count(&self) -> usize {
        self.accel.len()
    }

    /// Constant environment radiance (zero if none).
    #[inline]
    pub fn environment(&self) -> DVec3 {
        self.env.unwrap_or(DVec3::ZERO)
    }

    /// Closest surface along `ray`.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<Surface> {
        self.accel.intersect(ray).map(|h| self.surface(ray, h))
    }

    /// The first surface along `ray` if it is an emitter; `Err(false)` if the ray escaped to the
    /// environment; `Err(true)` otherwise: it hit a non-emitting surface, or it escaped from a
    /// scene without an environment (the two carry no light and are not told apart). Counts BVH
    /// queries in `rays`.
    ///
    /// When the scene has few emissive primitives (at most [`SMALL_EMITTER_SET`]), it tests them
    /// directly and then asks the BVH only whether anything lies in front of the nearest one (an
    /// any-hit query, cheaper than a closest hit); a ray that misses every emitter needs no BVH
    /// query at all unless an environment could be seen. The answer is the same as a closest-hit
    /// query's: the first hit is an emitter exactly when an emitter is hit and nothing is nearer.
    #[inline(always)]
    pub fn intersect_emitter(&self, ray: &Ray, rays: &mut u64) -> Result<Surface, bool> {
        if let Some(list) = &self.emitter_prims {
            return match self.accel.intersect_subset(ray, list) {
                Some(h) => {
                    // Stop just short of the emitter so that it does not block itself.
                    let front = Ray {
                        tmax: h.t * (1.0 - 1e-5),
                        ..*ray
                    };
                    *rays += 1;
                    if self.accel.occluded(&front) {
                        Err(true)
                    } else {
                        Ok(self.surface(ray, h))
                    }
                }
                None if self.env.is_none() => Err(true),
                None => {
                    *rays += 1;
                    if self.accel.occluded(ray) {
                        Err(true)
                    } else {
                        Err(false)
                    }
                }
            };
        }
        *rays += 1;
        let h = self.accel.intersect(ray).ok_or(false)?;
        let nt = self.tris.len() as u32;
        let shape = if h.prim < nt {
            self.tris[h.prim as usize].shape
        } else {
            self.spheres[(h.prim - nt) as usize].shape
        };
        if self.shapes[shape as usize].emitter == u32::MAX {
            return Err(true);
        }
        Ok(self.surface(ray, h))
    }

    /// Whether `ray` is blocked.
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    fn surface(&self, ray: &Ray, h: Hit) -> Surface {
        let nt = self.tris.len() as u32;
        if h.prim < nt {
            let t = &self.tris[h.prim as usize];
            // Barycentrics in f64 (Möller-Trumbore without bounds: the BVH already decided the hit).
            let pv = ray.d.cross(t.e2);
            let inv = 1.0 / t.e1.dot(pv);
            let s = ray.o - t.p0;
            let b1 = (s.dot(pv) * inv).clamp(0.0, 1.0);
            let b2 = (ray.d.dot(s.cross(t.e1)) * inv).clamp(0.0, 1.0 - b1);
            let p = t.p0 + t.e1 * b1 + t.e2 * b2;
            let ns = self.shading_normal(t, b1, b2);
            Surface {
                p,
                ng: t.ng,
                ns,
                shape: t.shape,
                t: h.t,
            }
        } else {
            let s = &self.spheres[(h.prim - nt) as usize];
            let n = (ray.o + ray.d * h.t - s.center).normalize();
            Surface {
                p: s.center + n * s.radius,
                ng: n,
                ns: n,
                shape: s.shape,
                t: h.t,
            }
        }
    }

    #[inline]
    fn shading_normal(&self, t: &TriData, b1: f64, b2: f64) -> DVec3 {
        if t.normals == u32::MAX {
            return t.ng;
        }
        let n = self.tri_normals[t.normals as usize];
        let ns = n[0] * (1.0 - b1 - b2) + n[1] * b1 + n[2] * b2;
        let len2 = ns.length_squared();
        if len2 > 1e-20 { ns / len2.sqrt() } else { t.ng }
    }

    /// The BSDF side seen from `wo`, or `None` if the surface is black from there (one-sided back).
    #[inline]
    pub fn shading(&self, s: &Surface, wo: DVec3) -> Option<Shading> {
        let b = &self.shapes[s.shape as usize].bsdf;
        if s.ns.dot(wo) > 0.0 {
            Some(Shading {
                frame: Frame::from_z(s.ns),
                albedo: b.front,
            })
        } else {
            b.back.map(|albedo| Shading {
                frame: Frame::from_z(-s.ns),
                albedo,
            })
        }
    }

    /// Diffuse BSDF value `albedo / pi` (times nothing: callers multiply the cosine) for `wi` on
    /// the same side as `wo`, else zero.
    #[inline]
    pub fn bsdf(sh: &Shading, wi: DVec3) -> DVec3 {
        if sh.frame.n.dot(wi) > 0.0 {
            sh.albedo * FRAC_1_PI
        } else {
            DVec3::ZERO
        }
    }

    /// Emitter index of the surface's shape, if it emits.
    #[inline]
    pub fn emitter_of(&self, s: &Surface) -> Option<u32> {
        let e = self.shapes[s.shape as usize].emitter;
        (e != u32::MAX).then_some(e)
    }

    /// Radiance emitted by surface `s` toward `wo` (front side only).
    #[inline]
    pub fn emitted(&self, s: &Surface, wo: DVec3) -> DVec3 {
        match self.emitter_of(s) {
            Some(e) if s.ns.dot(wo) > 0.0 => match &self.emitters[e as usize] {
                Emitter::Mesh { radiance, .. } | Emitter::Sphere { radiance, .. } => *radiance,
                Emitter::Constant { .. } => DVec3::ZERO,
            },
            _ => DVec3::ZERO,
        }
    }

    /// Offset origin for a ray leaving `p` (geometric normal `ng`) in direction `d`.
    #[inline]
    pub fn offset(p: DVec3, ng: DVec3, d: DVec3) -> DVec3 {
        let mag = RAY_EPS * (1.0 + p.abs().max_element());
        p + ng * mag.copysign(ng.dot(d))
    }

    /// A ray leaving surface `s` in unit direction `d`, up to distance `tmax`.
    #[inline]
    pub fn spawn(s: &Surface, d: DVec3, tmax: f64) -> Ray {
        Ray {
            o: Self::offset(s.p, s.ng, d),
            d,
            tmin: 0.0,
            tmax,
        }
    }

    /// A shadow ray from surface `s` toward light point `y` (stopping just short of `y`).
    #[inline]
    pub fn shadow_ray(s: &Surface, y: DVec3) -> Ray {
        let d0 = y - s.p;
        let o = Self::offset(s.p, s.ng, d0);
        let v = y - o;
        let dist = v.length();
        let tmax = (dist * (1.0 - 1e-6) - RAY_EPS * (1.0 + y.abs().max_element())).max(0.0);
        Ray {
            o,
            d: v / dist,
            tmin: 0.0,
            tmax,
        }
    }

    /// Sample a direction toward an emitter from point `x` (see the module docs). `u_sel` picks the
    /// emitter (and then the triangle), `u` the point. `None` when the sample carries no light
    /// (back side of the light, degenerate geometry).
    #[inline(always)]
    pub fn sample_light(&self, x: DVec3, u_sel: f64, u: DVec2) -> Option<LightSample> {
        let n = self.emitters.len();
        if n == 0 {
            return None;
        }
        let k = ((u_sel * n as f64) as usize).min(n - 1);
        let u_rem = (u_sel * n as f64 - k as f64).clamp(0.0, 1.0);
        let sel = 1.0 / n as f64;
        match &self.emitters[k] {
            Emitter::Mesh {
                radiance,
                tris,
                cdf,
                area,
            } => self.sample_mesh_light(x, u_rem, u, sel, *radiance, tris, cdf, *area),
            Emitter::Sphere {
                radiance,
                center,
                radius,
            } => Self::sample_sphere_light(x, u, sel, *radiance, *center, *radius),
            Emitter::Constant { radiance } => {
                let wi = warp::square_to_uniform_sphere(u);
                Some(LightSample {
                    wi,
                    y: x,
                    infinite: true,
                    radiance: *radiance,
                    pdf: sel * INV_4PI,
                })
            }
        }
    }

    /// [`World::sample_light`] on a mesh emitter chosen with probability `sel`: `u_rem` picks the
    /// triangle by area, `u` the point on it.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the emitter's fields, unpacked by the caller's match
    fn sample_mesh_light(
        &self,
        x: DVec3,
        u_rem: f64,
        u: DVec2,
        sel: f64,
        radiance: DVec3,
        tris: &[u32],
        cdf: &[f64],
        area: f64,
    ) -> Option<LightSample> {
        let i = cdf.partition_point(|&c| c <= u_rem).min(cdf.len() - 1);
        let t = &self.tris[tris[i] as usize];
        let planted = self.planted_light_factor(tris[i]);
        let b = warp::square_to_uniform_triangle(u);
        let y = t.p0 + t.e1 * b.y + t.e2 * b.z;
        let d = y - x;
        let r2 = d.length_squared();
        let r = r2.sqrt();
        let wi = d / r;
        let cos_y = t.ng.dot(wi).abs();
        let ns = self.shading_normal(t, b.y, b.z);
        if !(cos_y > 0.0 && r > 0.0) || ns.dot(wi) >= 0.0 {
            return None;
        }
        Some(LightSample {
            wi,
            y,
            infinite: false,
            radiance,
            pdf: planted * sel * r2 / (area * self.planted_cos(cos_y)),
        })
    }

    /// [`World::sample_light`] on a sphere emitter chosen with probability `sel`: uniform in the
    /// cone it subtends from `x`.
    #[inline(always)]
    fn sample_sphere_light(
        x: DVec3,
        u: DVec2,
        sel: f64,
        radiance: DVec3,
        center: DVec3,
        radius: f64,
    ) -> Option<LightSample> {
        let dc = center - x;
        let d2 = dc.length_squared();
        let r2 = radius * radius;
        if d2 <= r2 {
            // Inside: every point of the sphere shows its back side, which does not emit.
            return None;
        }
        let sin2 = r2 / d2;
        let one_minus_cos = sin2 / (1.0 + (1.0 - sin2).sqrt());
        let cos_max = 1.0 - one_minus_cos;
        let dist = d2.sqrt();
        let frame = Frame::from_z(dc / dist);
        let wi = frame
            .to_world(warp::square_to_uniform_cone(u, cos_max))
            .normalize();
        let mut t = super::bvh::intersect_sphere(center, radius, x, wi, 0.0, f64::INFINITY);
        if !t.is_finite() {
            // Grazing round-off at the cone's rim: use the tangent point.
            t = dc.dot(wi);
        }
        let y = x + wi * t;
        Some(LightSample {
            wi,
            y,
            infinite: false,
            radiance,
            pdf: sel / (TAU * one_minus_cos),
        })
    }

    /// Solid-angle density with which [`World::sample_light`] from `x` produces direction `wi`
    /// hitting emitter surface `s` (its front side). Zero for a non-emitting surface.
    #[inline]
    pub fn light_pdf_surface(&self, x: DVec3, wi: DVec3, s: &Surface) -> f64 {
        let Some(e) = self.emitter_of(s) else {
            return 0.0;
        };
        let sel = 1.0 / self.emitters.len() as f64;
        match &self.emitters[e as usize] {
            Emitter::Mesh { area, .. } => {
                let cos_y = s.ng.dot(wi).abs();
                if cos_y > 0.0 {
                    sel * (s.p - x).length_squared() / (area * self.planted_cos(cos_y))
                } else {
                    0.0
                }
            }
            Emitter::Sphere { center, radius, .. } => {
                let d2 = (*center - x).length_squared();
                let r2 = radius * radius;
                if d2 <= r2 {
                    return 0.0;
                }
                let sin2 = r2 / d2;
                sel / (TAU * sin2 / (1.0 + (1.0 - sin2).sqrt()))
            }
            Emitter::Constant { .. } => 0.0,
        }
    }

    /// The planted light-pdf factor for triangle `tri` of a mesh emitter: 1.05 for the first
    /// triangle of the first mesh emitter under [`Planted::LightPdf`], else 1.
    #[inline(always)]
    fn planted_light_factor(&self, tri: u32) -> f64 {
        if self.planted != Some(Planted::LightPdf) {
            return 1.0;
        }
        let first = self.emitters.iter().find_map(|e| match e {
            Emitter::Mesh { tris, .. } => tris.first().copied(),
            _ => None,
        });
        if first == Some(tri) { 1.05 } else { 1.0 }
    }

    /// `cos_y`, or 1 under [`Planted::LightCosine`] (the forgotten cosine at the light).
    #[inline(always)]
    fn planted_cos(&self, cos_y: f64) -> f64 {
        if self.planted == Some(Planted::LightCosine) {
            1.0
        } else {
            cos_y
        }
    }

    /// Solid-angle density of sampling the environment in any direction (0 without one).
    #[inline]
    pub fn light_pdf_environment(&self) -> f64 {
        if self.env.is_some() {
            INV_4PI / self.emitters.len() as f64
        } else {
            0.0
        }
    }
}

/// Append the triangles of mesh `m` (shape `si`) to `tris`, and their vertex normals to
/// `tri_normals`; with an `emitter` radiance, the emitter with its area-weighted triangle CDF.
fn push_mesh(
    m: &TriMesh,
    si: u32,
    emitter: Option<DVec3>,
    tris: &mut Vec<TriData>,
    tri_normals: &mut Vec<[DVec3; 3]>,
) -> Option<Emitter> {
    let first = tris.len() as u32;
    let mut cdf = Vec::with_capacity(m.triangles.len());
    let mut acc = 0.0;
    for t in &m.triangles {
        let v = t.map(|i| m.positions[i as usize]);
        let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
        let c = e1.cross(e2);
        acc += 0.5 * c.length();
        cdf.push(acc);
        let normals = if m.normals.is_empty() {
            u32::MAX
        } else {
            tri_normals.push(t.map(|i| m.normals[i as usize]));
            tri_normals.len() as u32 - 1
        };
        tris.push(TriData {
            p0: v[0],
            e1,
            e2,
            ng: c.normalize(),
            normals,
            shape: si,
        });
    }
    if let Some(radiance) = emitter {
        for c in &mut cdf {
            *c /= acc;
        }
        *cdf.last_mut().expect("validated meshes have triangles") = 1.0;
        let ids = (first..tris.len() as u32).collect();
        return Some(Emitter::Mesh {
            radiance,
            tris: ids,
            cdf,
            area: acc,
        });
    }
    None
}
