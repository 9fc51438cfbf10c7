//! Geometry, light-sampling densities, the integrators against each other and Mitsuba 3, and
//! reproducibility across thread counts.

use super::*;

// ---------------------------------------------------------------------------------------------
// Geometry

#[test]
fn camera_rays_hit_where_the_scene_says() {
    // Sphere of radius 1 at the origin, camera at z = 5 looking at it: the centre ray hits at
    // distance 4 with normal +z; one-sidedness: a ray from inside sees the back side.
    let dir = dir_with("sphere", &[]);
    let d = parse(
        &format!("<scene>{SENSOR}<shape type=\"sphere\"/></scene>"),
        &dir,
    )
    .unwrap();
    let w = World::new(&d);
    let r = Ray {
        o: DVec3::new(0.0, 0.0, 5.0),
        d: -DVec3::Z,
        tmin: 0.0,
        tmax: f64::INFINITY,
    };
    let s = w.intersect(&r).unwrap();
    assert!((s.p - DVec3::Z).length() < 1e-12 && (s.ns - DVec3::Z).length() < 1e-12);
    assert!(w.shading(&s, DVec3::Z).is_some());
    let inside = Ray {
        o: DVec3::ZERO,
        d: DVec3::X,
        tmin: 0.0,
        tmax: f64::INFINITY,
    };
    let s = w.intersect(&inside).unwrap();
    assert!((s.p - DVec3::X).length() < 1e-12);
    assert!(
        w.shading(&s, -DVec3::X).is_none(),
        "one-sided diffuse is black from behind"
    );
    // The pixel-centre ray of the camera goes through the image centre.
    let c = w.camera.ray(DVec2::new(4.0, 3.0));
    assert!((c.d + DVec3::Z).length() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Light sampling: the area-to-solid-angle conversion

/// For light sampling from point x, E[1 / p_w] over the sampled directions is the solid angle the
/// light subtends, and E[cos / p_w] its projected solid angle; both are also estimated with
/// uniform-sphere directions and ray casting, which does not use the Jacobian at all. Agreement
/// within 5 standard errors (false-alarm rate ~6e-7 per comparison for Gaussian errors).
#[test]
fn light_sampling_density_converts_area_to_solid_angle() {
    let d = load(CORNELL, 8);
    let w = World::new(&d);
    let mut pts = vec![DVec3::new(0.0, -0.99, 0.0), DVec3::new(-0.9, 0.5, -0.5)];
    // A point of the small-light scene, seeing the sphere light.
    let sl = load("experiments/scenes/small-light/small_light.xml", 8);
    let wsl = World::new(&sl);
    pts.push(DVec3::new(0.1, 0.01, 0.2));
    let n = 200_000;
    for (k, x) in pts.into_iter().enumerate() {
        let world = if k < 2 { &w } else { &wsl };
        let rng = mcverify::rng::Counter::new(3, "light-pdf", k as u64);
        let (mut s1, mut s2) = (0.0, 0.0);
        let (mut h1, mut h2) = (0.0, 0.0);
        for i in 0..n {
            let u = |j: u64| rng.f64_at(5 * i + j);
            if let Some(ls) = world.sample_light(x, u(0), DVec2::new(u(1), u(2))) {
                // Visible light only, as ray casting sees it.
                let hit = world
                    .intersect(&Ray {
                        o: x,
                        d: ls.wi,
                        tmin: 0.0,
                        tmax: f64::INFINITY,
                    })
                    .unwrap();
                if world.emitted(&hit, -ls.wi) != DVec3::ZERO {
                    let inv = 1.0 / ls.pdf;
                    s1 += inv;
                    s2 += inv * inv;
                    // The same direction traced: the surface hit must give the same density
                    // (what MIS relies on).
                    let p2 = world.light_pdf_surface(x, ls.wi, &hit);
                    assert!((p2 / ls.pdf - 1.0).abs() < 1e-3, "pdf {} vs {p2}", ls.pdf);
                }
            }
            let wdir = mcverify::warp::square_to_uniform_sphere(DVec2::new(u(3), u(4)));
            if let Some(hit) = world.intersect(&Ray {
                o: x,
                d: wdir,
                tmin: 0.0,
                tmax: f64::INFINITY,
            }) && world.emitted(&hit, -wdir) != DVec3::ZERO
            {
                let v = 4.0 * std::f64::consts::PI;
                h1 += v;
                h2 += v * v;
            }
        }
        let nf = n as f64;
        let (m1, m2) = (s1 / nf, h1 / nf);
        let se = ((s2 / nf - m1 * m1) / nf + (h2 / nf - m2 * m2) / nf).sqrt();
        assert!(m2 > 0.0, "the point sees the light");
        assert!(
            (m1 - m2).abs() < 5.0 * se,
            "point {k}: solid angle by light sampling {m1} vs by ray casting {m2} (se {se})"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Integrators

/// AO with cosine-weighted directions on a white scene under a constant environment of radiance 1
/// is, sample for sample, the `direct` integrator with cosine (BSDF) sampling: albedo 1 times
/// L = 1 times (cos / pi) / (cos / pi). Both consume the same sampler dimensions, so the images
/// agree to round-off.
#[test]
fn ao_equals_direct_lighting_of_a_white_scene_under_a_unit_sky() {
    let w = World::new(&load(CORNELL_AO, 24));
    let ao = render(&w, "ao", "cosine", 16, 9);
    let di = render(&w, "direct", "cosine", 16, 9);
    let worst = ao
        .image
        .data
        .iter()
        .zip(&di.image.data)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "max difference {worst}");
    // An open plane under the sky: every cosine sample is visible, AO is exactly 1.
    let dir = dir_with("plane", &[]);
    let d = parse(&format!("<scene>{SENSOR}<shape type=\"rectangle\"><transform name=\"to_world\"><scale value=\"100\"/></transform></shape></scene>"), &dir).unwrap();
    let out = render(&World::new(&d), "ao", "cosine", 4, 1);
    assert!(out.image.data.iter().all(|v| *v == DVec3::ONE));
}

/// Cornell-box AO (unbounded alpha) against Mitsuba 3's `direct` on the same white scene with a
/// unit sky (committed reference, 64 x 64, 65536 spp, llvm_ad_rgb). Channel mean within 0.5 %
/// and per-pixel z-scores consistent with noise (reference variance from ours, scaled by spp).
#[test]
fn ao_agrees_with_mitsuba_reference() {
    let w = World::new(&load(CORNELL_AO, 64));
    let out = render(&w, "ao", "uniform", 256, 21);
    check_against(&out, "tests/data/cornell_ao_mitsuba_64px.exr", 256, 65536);
}

fn check_against(out: &integrator::RenderOutput, reference: &str, spp: u64, ref_spp: u64) {
    let r = Image::read_exr(&root().join(reference)).unwrap();
    let ag = film::agreement(
        &out.estimate(),
        &film::Other::Scaled {
            image: &r,
            factor: spp as f64 / ref_spp as f64,
        },
    );
    // The same judgement the render study's `[mitsuba]` check makes.
    assert!(ag.failures().is_empty(), "{:?}: {ag:?}", ag.failures());
}

/// mcverify's `direct` (MIS, power heuristic) on the Cornell box against Mitsuba 3's converged
/// image (committed 64 x 64 reference rendered by scripts/mitsuba_reference.py). At 4096 spp: the
/// image mean's relative sd is 0.34 % at 256 spp (64 seeds) and so 0.085 % here, which puts the
/// 0.5 % bound 5.9 sd away (false-alarm rate < 1e-8 if Gaussian); 8 seeds at 4096 spp gave mean
/// diffs within 0.2 % and mean z^2 in [0.97, 1.03].
#[test]
fn direct_agrees_with_mitsuba_reference() {
    let w = World::new(&load(CORNELL, 64));
    let out = render(&w, "direct", "mis", 4096, 5);
    check_against(
        &out,
        "tests/data/cornell_direct_mitsuba_64px.exr",
        4096,
        65536,
    );
}

/// Every direct-lighting strategy estimates the same integral: channel means agree within 5
/// combined standard errors (false-alarm rate ~6e-7 per comparison).
#[test]
fn all_direct_strategies_agree() {
    let w = World::new(&load(CORNELL, 32));
    let base = render(&w, "direct", "mis", 64, 1);
    for (s, spp) in [
        ("uniform", 512),
        ("cosine", 256),
        ("light", 64),
        ("mis-balance", 64),
    ] {
        let o = render(&w, "direct", s, spp, 2);
        let n = (w.camera.width * w.camera.height) as f64;
        let (ma, mb) = (o.image.mean(), base.image.mean());
        let se = ((o.variance.mean() + base.variance.mean()) / n).powf(0.5);
        // Pixel means are independent, so the variance of the image mean is mean(var) / n.
        for c in 0..3 {
            assert!(
                (ma[c] - mb[c]).abs() < 5.0 * se[c],
                "{s}: {ma} vs {mb} (se {se})"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Reproducibility

#[test]
fn same_seed_same_image_for_any_thread_count() {
    let w = World::new(&load(CORNELL, 24));
    let pool = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let a = pool(1).install(|| render(&w, "direct", "mis", 4, 42));
    let b = pool(3).install(|| render(&w, "direct", "mis", 4, 42));
    assert_eq!(a.image, b.image);
    assert_eq!(a.variance, b.variance);
    let c = render(&w, "direct", "mis", 4, 43);
    assert_ne!(a.image, c.image);
    // Per-pixel decorrelation: neighbouring pixels of a flat, evenly lit wall do not repeat
    // each other's noise (identical values would betray shared samples).
    let same = a
        .image
        .data
        .windows(2)
        .filter(|p| p[0] == p[1] && p[0] != DVec3::ZERO)
        .count();
    assert!(same < a.image.data.len() / 20, "{same} equal neighbours");
}
