//! ZSobol: values, determinism, per-pixel distinctness, exact (0, 2)-net counts over pixels and
//! whole images, and a render that beats the independent sampler at equal spp.

use glam::UVec2;
use mcverify::render::integrator::{self, Integrator, RenderOptions};
use mcverify::render::scene::SceneDesc;
use mcverify::render::world::World;
use mcverify::sampler::{PointSet, Sampler, SamplerKind};
use mcverify::stats::nets::t_value;

fn zsobol(spp: u32, seed: u64) -> mcverify::sampler::AnySampler {
    SamplerKind::parse("zsobol", None, None)
        .unwrap()
        .build(spp as u64, seed)
        .unwrap()
}

fn draw(s: &mut mcverify::sampler::AnySampler, pixel: UVec2, i: u64) -> Vec<f64> {
    s.start(pixel, i);
    let mut v = vec![s.next_1d()];
    for _ in 0..4 {
        let p = s.next_2d();
        v.extend([p.x, p.y]);
    }
    v
}

#[test]
fn values_are_uniform_deterministic_and_differ_by_pixel_and_seed() {
    let mut s = zsobol(16, 4);
    let mut t = zsobol(16, 4);
    let mut other_seed = zsobol(16, 5);
    for pixel in [
        UVec2::ZERO,
        UVec2::new(1, 0),
        UVec2::new(7, 300),
        UVec2::new(65535, 65535),
        UVec2::new(70000, 3),
        UVec2::new(u32::MAX, u32::MAX),
    ] {
        for i in [0u64, 1, 15, 16, 1000, u32::MAX as u64, 1 << 32, u64::MAX] {
            let a = draw(&mut s, pixel, i);
            assert!(
                a.iter().all(|x| (0.0..1.0).contains(x)),
                "{pixel} {i}: {a:?}"
            );
            // Deterministic in (seed, pixel, index, dimension), whatever was drawn before.
            let _ = draw(&mut t, pixel + UVec2::ONE, i ^ 1);
            assert_eq!(a, draw(&mut t, pixel, i));
            assert_ne!(a, draw(&mut other_seed, pixel, i));
            // Another pixel gets other points.
            let b = draw(&mut s, UVec2::new(pixel.x ^ 1, pixel.y), i);
            assert!(a.iter().zip(&b).all(|(x, y)| x != y), "{pixel} {i}");
        }
    }
}

/// Dimensions `(2 pair, 2 pair + 1)` of every sample of the pixels `[x0, x0 + w) x [y0, y0 + w)`.
fn pair_points(spp: u32, seed: u64, x0: u32, y0: u32, w: u32, pair: usize) -> PointSet {
    let mut s = zsobol(spp, seed);
    let mut data = Vec::new();
    for y in y0..y0 + w {
        for x in x0..x0 + w {
            for i in 0..spp as u64 {
                s.start(UVec2::new(x, y), i);
                let mut p = s.next_2d();
                for _ in 0..pair {
                    p = s.next_2d();
                }
                data.extend([p.x, p.y]);
            }
        }
    }
    PointSet::new(2, data)
}

#[test]
fn pixels_quads_and_images_are_0_2_nets() {
    // t = 0 counted exactly: every elementary interval of area 1/n holds one point. spp = 4^j
    // and 2 * 4^j (the lone base-2 digit), images 2^k x 2^k at the origin, each pixel, and an
    // aligned 2 x 2 quad away from the origin; first and third dimension pairs; three seeds.
    for seed in [1u64, 2, 3] {
        for spp in [1u32, 2, 4, 8, 16, 64] {
            for pair in [0usize, 2] {
                for k in [1u32, 2, 3] {
                    let w = 1 << k;
                    let ps = pair_points(spp, seed, 0, 0, w, pair);
                    assert_eq!(
                        t_value(&ps, &[0, 1], 1 << 40).unwrap(),
                        0,
                        "{w}x{w} image, spp {spp}, pair {pair}, seed {seed}"
                    );
                }
                for (x0, y0, w) in [(0u32, 0u32, 1u32), (5, 2, 1), (6, 10, 2), (40, 8, 4)] {
                    let ps = pair_points(spp, seed, x0, y0, w, pair);
                    assert_eq!(
                        t_value(&ps, &[0, 1], 1 << 40).unwrap(),
                        0,
                        "pixels ({x0}, {y0}) + {w}, spp {spp}, pair {pair}, seed {seed}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_non_power_of_two_spp_pixel_is_a_prefix_of_a_net() {
    // spp = 12 uses the first 12 of its 16 indices: the pixel's 16 indices are a (0, 4, 2)-net,
    // so the 12 points fall in distinct intervals of area 1/16 in every shape.
    let mut s = zsobol(12, 9);
    for shape in 0..=4u32 {
        let (nx, ny) = (1u32 << shape, 1u32 << (4 - shape));
        let mut seen = std::collections::HashSet::new();
        for i in 0..12 {
            s.start(UVec2::new(3, 3), i);
            let p = s.next_2d();
            let cell = ((p.x * nx as f64) as u32, (p.y * ny as f64) as u32);
            assert!(seen.insert(cell), "shape {nx}x{ny}: two points in {cell:?}");
        }
    }
}

#[test]
fn zsobol_renders_with_lower_error_than_independent() {
    // Cornell box AO (cosine), 32 x 32, 16 spp, fixed seeds; reference: independent at 2048 spp
    // (its noise is sqrt(128) ~ 11x below the 16-spp renders'). Sobol-type samplers put 16
    // stratified samples in each pixel, so their RMSE is clearly below independent's (the issue
    // measured 0.0094 against 0.0213 for sobol-owen at 256 spp on the AO-detail scene).
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let desc = SceneDesc::load(
        &root.join("experiments/scenes/cornell-box/cornell_box_ao.xml"),
        &[("res".into(), "32".into())],
    )
    .unwrap();
    let world = World::new(&desc);
    let integ = Integrator::from_names("ao", Some("cosine"), f64::INFINITY).unwrap();
    let render = |name: &str, spp: u32, seed: u64| {
        let s = mcverify::render::samplers::build(name, spp, seed).unwrap();
        let out = integrator::render(&world, &integ, &s, &RenderOptions::default());
        assert_eq!(out.stats.nonfinite_samples, 0);
        out.image
    };
    let reference = render("independent", 2048, 99);
    let rmse = |img: &mcverify::render::film::Image| {
        let se: f64 = img
            .data
            .iter()
            .zip(&reference.data)
            .map(|(a, b)| (*a - *b).length_squared() / 3.0)
            .sum();
        (se / img.data.len() as f64).sqrt()
    };
    let z = rmse(&render("zsobol", 16, 1));
    let ind = rmse(&render("independent", 16, 1));
    let sob = rmse(&render("sobol-owen", 16, 1));
    println!("RMSE at 16 spp: zsobol {z:.5}, sobol-owen {sob:.5}, independent {ind:.5}");
    assert!(z < 0.8 * ind, "zsobol {z} vs independent {ind}");
}
