//! Chi-square test of light-sampled directions, and the emitter shortcut against closest hits.

use super::*;
use mcverify::stats::chi2::source::StreamRng;

/// Chi-square test (the crate's `stats::chi2` harness) of the directions that light sampling
/// produces toward the Cornell box's ceiling light, against the solid-angle density the
/// integrators divide by (`World::light_pdf_surface`, found by tracing each direction). The
/// histogram lives on the sphere in a frame that puts the light on the equator, where the
/// (phi, z) cells are fine enough to resolve it; the support is the spherical quadrilateral the
/// light subtends. One test per shading point at alpha = 1 % (fixed seeds: deterministic). A
/// density that forgets the `cos(theta_y)` of the Jacobian must be rejected.
#[test]
fn light_direction_sampling_passes_chi_square() {
    use mcverify::math::Frame;
    use mcverify::stats::chi2::{Config, StreamSource, run};
    use mcverify::stats::domain::Domain;
    use mcverify::warp::{SphericalPiece, Support, spherical_polygon_normals};
    use rand::Rng;
    let d = load(CORNELL, 8);
    let w = World::new(&d);
    let light = d.shapes.iter().find(|s| s.emitter.is_some()).unwrap();
    let Geometry::Mesh(m) = &light.geometry else {
        panic!()
    };
    let centre = m.positions.iter().copied().sum::<DVec3>() / m.positions.len() as f64;
    for (k, x) in [DVec3::new(0.0, 0.5, 0.0), DVec3::new(-0.8, 0.6, 0.7)]
        .into_iter()
        .enumerate()
    {
        let f = Frame::from_z((centre - x).normalize());
        // World -> histogram frame: the light's centre goes to +x (the equator).
        let to_h = |v: DVec3| {
            let l = f.to_local(v);
            DVec3::new(l.z, l.x, l.y)
        };
        let from_h = |h: DVec3| f.to_world(DVec3::new(h.y, h.z, h.x));
        let corners: Vec<DVec3> = m
            .positions
            .iter()
            .map(|p| to_h((*p - x).normalize()))
            .collect();
        let support = Support::Sphere(vec![SphericalPiece::Polygon {
            normals: spherical_polygon_normals(&corners),
        }]);
        let src = StreamSource::new(
            mcverify::rng::key(7, "light-chi2", k as u64),
            |r: &mut StreamRng| {
                let u = |r: &mut StreamRng| mcverify::rng::u64_to_unit(r.next_u64());
                let (a, b, c) = (u(r), u(r), u(r));
                w.sample_light(x, a, DVec2::new(b, c))
                    .map_or(DVec3::ZERO, |ls| to_h(ls.wi))
            },
        );
        let pdf = |h: DVec3| {
            let wi = from_h(h);
            match w.intersect(&Ray {
                o: x,
                d: wi,
                tmin: 0.0,
                tmax: f64::INFINITY,
            }) {
                Some(s) => w.light_pdf_surface(x, wi, &s),
                None => 0.0,
            }
        };
        let cfg = Config {
            samples: 400_000,
            seed: 11,
            ..Config::default()
        };
        let out = run(
            &format!("cornell_light_from_{k}"),
            Domain::Sphere,
            &support,
            &src,
            pdf,
            None::<fn(DVec3) -> Option<DVec2>>,
            &cfg,
        )
        .unwrap();
        assert!(out.accepted, "point {k}: {}", out.reason);
        // The same samples against a density without cos(theta_y) (renormalised by its own
        // integral, so only the shape is wrong): rejected.
        let wrong = |h: DVec3| {
            let wi = from_h(h);
            match w.intersect(&Ray {
                o: x,
                d: wi,
                tmin: 0.0,
                tmax: f64::INFINITY,
            }) {
                Some(s) if w.emitter_of(&s).is_some() => {
                    (s.p - x).length_squared() * s.ng.dot(wi).abs().powi(0)
                }
                _ => 0.0,
            }
        };
        let norm = {
            // Integral of `wrong` over the sphere, by the light-sampling estimator E[wrong / p].
            let n = 200_000;
            let c = mcverify::rng::Counter::new(1, "norm", k as u64);
            (0..n)
                .filter_map(|i| {
                    w.sample_light(
                        x,
                        c.f64_at(3 * i),
                        DVec2::new(c.f64_at(3 * i + 1), c.f64_at(3 * i + 2)),
                    )
                })
                .map(|ls| wrong(to_h(ls.wi)) / ls.pdf)
                .sum::<f64>()
                / n as f64
        };
        let bad = run(
            &format!("cornell_light_wrong_{k}"),
            Domain::Sphere,
            &support,
            &src,
            |h| wrong(h) / norm,
            None::<fn(DVec3) -> Option<DVec2>>,
            &cfg,
        )
        .unwrap();
        assert!(
            !bad.accepted && bad.p_value.unwrap_or(0.0) < 1e-6,
            "point {k}: {}",
            bad.reason
        );
    }
}

/// The emitter shortcut of `World::intersect_emitter` (test the few emissive primitives, then
/// an any-hit query in front of the nearest) answers exactly as a closest-hit query would, on
/// scenes with a mesh light, a sphere light, and an environment.
#[test]
fn emitter_shortcut_agrees_with_closest_hit() {
    for (scene, origin) in [
        (CORNELL, DVec3::new(0.0, 0.0, 0.0)),
        (
            "experiments/scenes/small-light/small_light.xml",
            DVec3::new(0.0, 0.3, 0.8),
        ),
        (CORNELL_AO, DVec3::new(0.0, 0.0, 0.5)),
    ] {
        let w = World::new(&load(scene, 8));
        let c = mcverify::rng::Counter::new(4, "shortcut", 0);
        let (mut hits, mut rays) = (0, 0u64);
        for i in 0..200_000u64 {
            let d = mcverify::warp::square_to_uniform_sphere(DVec2::new(
                c.f64_at(2 * i),
                c.f64_at(2 * i + 1),
            ));
            let ray = Ray {
                o: origin,
                d,
                tmin: 0.0,
                tmax: f64::INFINITY,
            };
            let full = match w.intersect(&ray) {
                Some(s) if w.emitter_of(&s).is_some() => Some(s.p),
                Some(_) => None,
                // Escaping counts as reaching the environment only if there is one.
                None if w.environment() != DVec3::ZERO => Some(DVec3::INFINITY),
                None => None,
            };
            let fast = match w.intersect_emitter(&ray, &mut rays) {
                Ok(s) => Some(s.p),
                Err(true) => None,
                Err(false) => Some(DVec3::INFINITY),
            };
            match (full, fast) {
                (Some(a), Some(b)) if a.is_finite() => {
                    assert!((a - b).length() < 1e-6, "{scene}: {a} vs {b}");
                    hits += 1;
                }
                (a, b) => assert_eq!(a, b, "{scene}: ray {i} {d}"),
            }
        }
        assert!(
            hits > 0 || scene == CORNELL_AO,
            "{scene}: the light is never hit"
        );
    }
}
