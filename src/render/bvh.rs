//! Ray queries against all primitives of a scene through one compressed wide BVH built by `obvhs`
//! (the only file of the crate that sees `obvhs`).
//!
//! Traversal and triangle tests run in f32 (the BVH's own precision, and Mitsuba 3's `scalar_rgb`);
//! spheres are tested in f64 because the quadratic loses precision fast. Callers recompute the hit
//! point in f64 from the primitive (see `World`), so the f32 distance only has to pick the right
//! primitive. Limits inherited from `obvhs`: node boxes ignore the first 1e-4 of a ray (its fixed
//! box epsilon), so secondary rays must start offset from their surface (they do, see `World`),
//! and geometry closer than 1e-4 to a ray origin is not seen.

use glam::{DVec3, UVec2, Vec3A};
use obvhs::{Boundable, BvhBuildParams, aabb::Aabb, cwbvh::CwBvh};
use std::time::{Duration, Instant};

/// A ray `o + t d`, `tmin <= t <= tmax`, `d` of unit length (so `t` is a distance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Origin.
    pub o: DVec3,
    /// Unit direction.
    pub d: DVec3,
    /// Smallest accepted distance.
    pub tmin: f64,
    /// Largest accepted distance (may be infinite).
    pub tmax: f64,
}

/// The closest hit: primitive index (triangles first, then spheres, in the order given to
/// [`Accel::build`]) and distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Primitive index.
    pub prim: u32,
    /// Distance along the ray (f32 accuracy).
    pub t: f64,
}

#[derive(Clone, Copy)]
struct TriF32 {
    v0: Vec3A,
    e1: Vec3A,
    e2: Vec3A,
}

struct PrimBox(Aabb);

impl Boundable for PrimBox {
    fn aabb(&self) -> Aabb {
        self.0
    }
}

/// Sphere slot in BVH order: centre, radius.
#[derive(Clone, Copy)]
enum Slot {
    Tri(TriF32),
    Sphere(DVec3, f64),
}

/// The acceleration structure. Shareable across threads; queries allocate nothing.
pub struct Accel {
    bvh: CwBvh,
    /// Primitives in BVH leaf order.
    slots: Vec<Slot>,
    /// BVH order -> caller's primitive index.
    original: Vec<u32>,
    /// Caller's primitive index -> BVH order.
    slot_of: Vec<u32>,
}

fn v3a(v: DVec3) -> Vec3A {
    Vec3A::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Möller-Trumbore ray-triangle test (Möller and Trumbore, "Fast, minimum storage ray-triangle
/// intersection", JGT 2(1), 1997; PBRT 4th ed. §6.5.3 discusses watertight alternatives). Returns
/// the distance, or infinity on a miss. Both sides are hit.
#[inline(always)]
fn intersect_tri(t: &TriF32, o: Vec3A, d: Vec3A, tmin: f32, tmax: f32) -> f32 {
    // Early exits: most candidate triangles of a BVH leaf are misses, and rejecting on u first
    // skips the second cross product.
    let p = d.cross(t.e2);
    let det = t.e1.dot(p);
    if det == 0.0 {
        return f32::INFINITY;
    }
    let inv = 1.0 / det;
    let s = o - t.v0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return f32::INFINITY;
    }
    let q = s.cross(t.e1);
    let v = d.dot(q) * inv;
    let dist = t.e2.dot(q) * inv;
    let hit = v >= 0.0 && u + v <= 1.0 && dist >= tmin && dist <= tmax;
    if hit { dist } else { f32::INFINITY }
}

/// Ray-sphere test in f64 with the numerically careful discriminant of PBRT 4th ed. §6.8.2
/// (`r^2 - |f|^2` with `f` the offset from the centre to the ray's closest point). Returns the
/// nearest distance in `[tmin, tmax]`, or infinity.
#[inline]
pub fn intersect_sphere(c: DVec3, r: f64, ray_o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> f64 {
    let oc = ray_o - c;
    let b = oc.dot(d);
    let f = oc - b * d;
    let disc = r * r - f.length_squared();
    if disc < 0.0 {
        return f64::INFINITY;
    }
    let sq = disc.sqrt();
    // q has the sign of -b, so the two roots are computed without cancellation.
    let q = if b > 0.0 { -b - sq } else { -b + sq };
    let c0 = oc.length_squared() - r * r;
    let (mut t0, mut t1) = (q, if q != 0.0 { c0 / q } else { q });
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    if t0 >= tmin && t0 <= tmax {
        t0
    } else if t1 >= tmin && t1 <= tmax {
        t1
    } else {
        f64::INFINITY
    }
}

impl Accel {
    /// Build over `tris` (world-space vertex triples) followed by `spheres` (centre, radius).
    /// Returns the structure and the build time.
    pub fn build(tris: &[[DVec3; 3]], spheres: &[(DVec3, f64)]) -> (Accel, Duration) {
        let start = Instant::now();
        let mut boxes = Vec::with_capacity(tris.len() + spheres.len());
        let mut all = Vec::with_capacity(tris.len() + spheres.len());
        for t in tris {
            let v = [v3a(t[0]), v3a(t[1]), v3a(t[2])];
            boxes.push(PrimBox(Aabb::from_points(&v)));
            all.push(Slot::Tri(TriF32 {
                v0: v[0],
                e1: v[1] - v[0],
                e2: v[2] - v[0],
            }));
        }
        for &(c, r) in spheres {
            // Pad by f32 round-off so the f64 sphere never pokes out of its f32 box.
            let pad = (r + c.abs().max_element()) as f32 * 1e-6;
            let e = Vec3A::splat(r as f32 + pad);
            boxes.push(PrimBox(Aabb::new(v3a(c) - e, v3a(c) + e)));
            all.push(Slot::Sphere(c, r));
        }
        let bvh = if boxes.is_empty() {
            CwBvh::default()
        } else {
            obvhs::cwbvh::builder::build_cwbvh(
                &boxes,
                BvhBuildParams::medium_build(),
                &mut Duration::default(),
            )
        };
        let original = bvh.primitive_indices.clone();
        let mut slot_of = vec![0u32; original.len()];
        for (slot, &orig) in original.iter().enumerate() {
            slot_of[orig as usize] = slot as u32;
        }
        let slots = original.iter().map(|&i| all[i as usize]).collect();
        (
            Accel {
                bvh,
                slots,
                original,
                slot_of,
            },
            start.elapsed(),
        )
    }

    /// Number of primitives.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there is no primitive.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    #[inline(always)]
    fn slot_hit(&self, id: usize, o: Vec3A, d: Vec3A, tmin: f32, tmax: f32, ray: &Ray) -> f32 {
        match &self.slots[id] {
            Slot::Tri(t) => intersect_tri(t, o, d, tmin, tmax),
            Slot::Sphere(c, r) => {
                intersect_sphere(*c, *r, ray.o, ray.d, ray.tmin, tmax as f64) as f32
            }
        }
    }

    #[inline(always)]
    fn obvhs_ray(ray: &Ray) -> obvhs::ray::Ray {
        let tmax = if ray.tmax.is_finite() {
            ray.tmax as f32
        } else {
            f32::INFINITY
        };
        // Adding +0.0 turns -0.0 into +0.0: obvhs picks the child order from `d < 0` but inverts
        // the direction with the sign of `signum(d)`, which disagree for -0.0, and then misses
        // every box for axis-aligned rays such as -z.
        let d = v3a(ray.d) + Vec3A::ZERO;
        obvhs::ray::Ray::new(v3a(ray.o), d, ray.tmin as f32, tmax)
    }

    /// Closest hit along `ray`, if any.
    ///
    /// The traversal loop is obvhs's `traverse!` macro expanded here (the same loop as its
    /// `ray_traverse`), so that it is inlined into the caller and compiled with the caller's
    /// target features (the AVX2 version of the render loop).
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if self.slots.is_empty() {
            return None;
        }
        let mut r = Self::obvhs_ray(ray);
        let mut state = self.bvh.new_traversal(r.direction);
        let mut node;
        let mut best = u32::MAX;
        obvhs::traverse!(
            self.bvh,
            node,
            state,
            node.intersect_ray(&r, state.oct_inv4),
            {
                let t = self.slot_hit(
                    state.primitive_id as usize,
                    r.origin,
                    r.direction,
                    r.tmin,
                    r.tmax,
                    ray,
                );
                if t < r.tmax {
                    best = state.primitive_id;
                    r.tmax = t;
                }
            }
        );
        (best != u32::MAX).then(|| Hit {
            prim: self.original[best as usize],
            t: r.tmax as f64,
        })
    }

    /// Closest hit along `ray` among the listed primitives only (caller's indices), by testing
    /// each: for a handful of primitives (the emitters) this is cheaper than a traversal.
    #[inline(always)]
    pub fn intersect_subset(&self, ray: &Ray, prims: &[u32]) -> Option<Hit> {
        let r = Self::obvhs_ray(ray);
        let (mut best, mut tmax) = (u32::MAX, r.tmax);
        for &p in prims {
            let t = self.slot_hit(
                self.slot_of[p as usize] as usize,
                r.origin,
                r.direction,
                r.tmin,
                tmax,
                ray,
            );
            if t < tmax {
                best = p;
                tmax = t;
            }
        }
        (best != u32::MAX).then_some(Hit {
            prim: best,
            t: tmax as f64,
        })
    }

    /// Whether anything blocks `ray` within `[tmin, tmax]` (any hit ends the traversal).
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray) -> bool {
        if self.slots.is_empty() {
            return false;
        }
        let r = Self::obvhs_ray(ray);
        let mut state = self.bvh.new_traversal(r.direction);
        let mut node;
        let mut blocked = false;
        // A labelled block: a plain `break` would only leave the macro's inner primitive loop.
        'traversal: {
            obvhs::traverse!(
                self.bvh,
                node,
                state,
                node.intersect_ray(&r, state.oct_inv4),
                {
                    if self.slot_hit(
                        state.primitive_id as usize,
                        r.origin,
                        r.direction,
                        r.tmin,
                        r.tmax,
                        ray,
                    ) < r.tmax
                    {
                        blocked = true;
                        break 'traversal;
                    }
                }
            );
        }
        blocked
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: DVec3, d: DVec3) -> Ray {
        Ray {
            o,
            d: d.normalize(),
            tmin: 0.0,
            tmax: f64::INFINITY,
        }
    }

    #[test]
    fn triangle_hits_inside_and_misses_outside() {
        let tri = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let (a, _) = Accel::build(&[tri], &[]);
        let h = a
            .intersect(&ray(DVec3::new(0.25, 0.25, 2.0), -DVec3::Z))
            .unwrap();
        assert_eq!(h.prim, 0);
        assert!((h.t - 2.0).abs() < 1e-6);
        // From behind too (both sides are hit).
        assert!(
            a.intersect(&ray(DVec3::new(0.25, 0.25, -2.0), DVec3::Z))
                .is_some()
        );
        assert!(
            a.intersect(&ray(DVec3::new(0.75, 0.75, 2.0), -DVec3::Z))
                .is_none()
        );
        assert!(
            a.intersect(&ray(DVec3::new(0.25, 0.25, 2.0), DVec3::Z))
                .is_none()
        );
        let mut r = ray(DVec3::new(0.25, 0.25, 2.0), -DVec3::Z);
        r.tmax = 1.9;
        assert!(!a.occluded(&r));
        r.tmax = 2.1;
        assert!(a.occluded(&r));
    }

    #[test]
    fn sphere_hits_near_root_and_inside() {
        let (a, _) = Accel::build(&[], &[(DVec3::new(0.0, 0.0, -5.0), 1.0)]);
        let h = a.intersect(&ray(DVec3::ZERO, -DVec3::Z)).unwrap();
        assert!((h.t - 4.0).abs() < 1e-6, "{}", h.t);
        let inside = intersect_sphere(DVec3::ZERO, 1.0, DVec3::ZERO, DVec3::X, 0.0, f64::INFINITY);
        assert!((inside - 1.0).abs() < 1e-15);
        // Grazing miss and far-away precision: a unit sphere 1e6 away.
        assert!(
            intersect_sphere(
                DVec3::new(0.0, 1.000001, -5.0),
                1.0,
                DVec3::ZERO,
                -DVec3::Z,
                0.0,
                f64::INFINITY
            )
            .is_infinite()
        );
        let far = intersect_sphere(
            DVec3::new(0.0, 0.0, -1e6),
            1.0,
            DVec3::ZERO,
            -DVec3::Z,
            0.0,
            f64::INFINITY,
        );
        assert!((far - (1e6 - 1.0)).abs() < 1e-6);
    }

    #[test]
    fn closest_of_many() {
        let mut tris = vec![];
        for k in 0..50 {
            let z = -(k as f64) - 1.0;
            tris.push([
                DVec3::new(-1.0, -1.0, z),
                DVec3::new(3.0, -1.0, z),
                DVec3::new(-1.0, 3.0, z),
            ]);
        }
        let (a, _) = Accel::build(&tris, &[(DVec3::new(0.0, 0.0, -0.5), 0.1)]);
        let h = a
            .intersect(&ray(DVec3::new(0.2, 0.2, 0.0), -DVec3::Z))
            .unwrap();
        assert_eq!(h.prim, 0);
        let h = a
            .intersect(&ray(DVec3::new(0.0, 0.0, 0.0), -DVec3::Z))
            .unwrap();
        assert_eq!(h.prim, 50, "the sphere in front");
    }
}
