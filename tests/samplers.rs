//! Sampler properties: revisit consistency, fill == trait path, exact stratification, published
//! sequences, SciPy fixtures, uniformity of randomised points, and input validation.

use glam::UVec2;
use mcverify::sampler::radical_inverse::{self, PRIMES, radical_inverse};
use mcverify::sampler::{
    AnySampler, HaltonRandomize, PointSet, Sampler, SamplerError, SamplerKind, SobolRandomize,
    points, sobol_u32,
};
use mcverify::stats::discrepancy::{Method, discrepancy};
use mcverify::stats::stratification::{elementary_intervals, halton_boxes, latin, strata};
use statrs::distribution::{ChiSquared, ContinuousCDF};

fn kind(name: &str, randomize: Option<&str>) -> SamplerKind {
    SamplerKind::parse(name, randomize, None).unwrap()
}

fn all_kinds() -> Vec<SamplerKind> {
    let mut v = SamplerKind::catalog();
    v.push(SamplerKind::Stratified {
        strata: Some([16, 4]),
    });
    v.push(SamplerKind::Cmj {
        strata: Some([4, 16]),
    });
    v
}

/// Draw a mixed sequence of 1D and 2D requests (7 dimensions) at (pixel, index).
fn draw(s: &mut AnySampler, pixel: UVec2, index: u32) -> Vec<f64> {
    s.start(pixel, index.into());
    let a = s.next_1d();
    let b = s.next_2d();
    let c = s.next_pixel_2d();
    let d = s.next_1d();
    let e = s.next_1d();
    vec![a, b.x, b.y, c.x, c.y, d, e]
}

#[test]
fn revisiting_gives_identical_values_in_any_order() {
    let visits: Vec<(UVec2, u32)> = (0..40u32)
        .map(|k| (UVec2::new(k % 5, (k * 7) % 3), (k * 13) % 64))
        .collect();
    for kind in all_kinds() {
        let mut s = kind.build(64, 11).unwrap();
        let forward: Vec<Vec<f64>> = visits.iter().map(|&(p, i)| draw(&mut s, p, i)).collect();
        let mut s2 = kind.build(64, 11).unwrap();
        let mut backward: Vec<Vec<f64>> = visits
            .iter()
            .rev()
            .map(|&(p, i)| draw(&mut s2, p, i))
            .collect();
        backward.reverse();
        assert_eq!(forward, backward, "{}", kind.id());
        // Interleaving with another pixel in between changes nothing either.
        for (&(p, i), f) in visits.iter().zip(&forward) {
            let _ = draw(&mut s, p + UVec2::ONE, i ^ 1);
            assert_eq!(&draw(&mut s, p, i), f, "{}", kind.id());
        }
        for v in forward.iter().flatten() {
            assert!((0.0..1.0).contains(v), "{} gave {v}", kind.id());
        }
    }
}

#[test]
fn pixels_and_seeds_are_decorrelated_where_they_should_be() {
    for kind in all_kinds() {
        let mut a = kind.build(64, 1).unwrap();
        let mut b = kind.build(64, 2).unwrap();
        let va: Vec<Vec<f64>> = (0..64).map(|i| draw(&mut a, UVec2::new(0, 0), i)).collect();
        let vp: Vec<Vec<f64>> = (0..64).map(|i| draw(&mut a, UVec2::new(1, 0), i)).collect();
        let vs: Vec<Vec<f64>> = (0..64).map(|i| draw(&mut b, UVec2::new(0, 0), i)).collect();
        let deterministic = matches!(
            kind,
            SamplerKind::Naive
                | SamplerKind::Halton {
                    randomize: HaltonRandomize::None
                }
                | SamplerKind::Sobol {
                    randomize: SobolRandomize::None
                }
        );
        assert_eq!(va == vp, deterministic, "{}: pixels", kind.id());
        assert_eq!(va == vs, deterministic, "{}: seeds", kind.id());
    }
}

#[test]
fn fill_is_bit_identical_to_the_trait_path() {
    for kind in all_kinds() {
        for dims in [1u32, 2, 3, 5] {
            let n = 64u32;
            let fast = points(&kind, n as u64, dims as u64, 5, 3).unwrap();
            let mut s = kind.build(n as u64, 5).unwrap();
            let mut slow = Vec::new();
            for i in 0..n {
                s.start(UVec2::new(3, 0), i.into());
                let mut k = 0;
                while k + 1 < dims {
                    let v = s.next_2d();
                    slow.extend([v.x, v.y]);
                    k += 2;
                }
                if k < dims {
                    slow.push(s.next_1d());
                }
            }
            let same = fast
                .data
                .iter()
                .zip(&slow)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(
                same && fast.data.len() == slow.len(),
                "{} dims {dims}",
                kind.id()
            );
        }
    }
    // Across parallel chunk boundaries and past the 1024 dimensions with their own base.
    for kind in [
        kind("halton", Some("permute")),
        kind("sobol", Some("owen")),
        kind("halton", Some("offset")),
    ] {
        let fast = points(&kind, 10_000, 3, 9, 0).unwrap();
        let mut s = kind.build(10_000, 9).unwrap();
        for i in [0u32, 8191, 8192, 8193, 9999] {
            s.start(UVec2::ZERO, i.into());
            let v = s.next_2d();
            assert_eq!(
                (v.x, v.y, s.next_1d()),
                (
                    fast.point(i as usize)[0],
                    fast.point(i as usize)[1],
                    fast.point(i as usize)[2]
                )
            );
        }
    }
    let wide = points(&kind("sobol", Some("owen")), 8, 1030, 1, 0).unwrap_err();
    assert!(matches!(
        wide,
        SamplerError::TooManyDims { limit: 1024, .. }
    ));
}

#[test]
fn sobol_dims_0_1_are_a_0_2_sequence_for_every_scramble() {
    for r in SobolRandomize::ALL {
        for replicate in 0..3 {
            let ps = points(
                &SamplerKind::Sobol { randomize: r },
                1 << 12,
                2,
                17,
                replicate,
            )
            .unwrap();
            for m in 0..=12 {
                let prefix = ps.prefix(1 << m);
                for c in elementary_intervals(&prefix, 0, 1, m) {
                    assert!(c.pass, "sobol-{} replicate {replicate}: {c:?}", r.name());
                }
            }
        }
    }
}

#[test]
fn sobol_blocks_are_nets_in_higher_dimensions_too() {
    // Each 1D projection of the first 2^m points is one point per interval of length 2^-m.
    let ps = points(&kind("sobol", Some("owen")), 1 << 10, 64, 3, 0).unwrap();
    for k in 0..64 {
        assert!(latin(&ps, k).pass, "dimension {k}");
    }
}

#[test]
fn halton_2_3_boxes_hold_one_point_for_every_randomisation() {
    for r in HaltonRandomize::ALL {
        let ps = points(
            &SamplerKind::Halton { randomize: r },
            2usize.pow(6) as u64 * 81,
            2,
            23,
            1,
        )
        .unwrap();
        for i in 0..=6 {
            for j in 0..=4 {
                let c = halton_boxes(&ps, 0, 1, i, j);
                assert!(c.pass, "halton-{}: {c:?}", r.name());
            }
        }
    }
}

#[test]
fn halton_works_in_high_dimension() {
    // Dimension k alone: the first b_k points fall one per interval [j/b, (j+1)/b), for all 1024 bases
    // we test the first 300 dimensions with b <= 1993 points each.
    for r in HaltonRandomize::ALL {
        let ps = points(&SamplerKind::Halton { randomize: r }, 1993, 300, 5, 0).unwrap();
        for k in 0..300 {
            let b = PRIMES[k] as usize;
            let col = PointSet::new(1, ps.iter().take(b).map(|p| p[k]).collect());
            let c = latin(&col, 0);
            assert!(
                c.pass,
                "halton-{} dimension {k} (base {b}): {c:?}",
                r.name()
            );
        }
    }
    let ps = points(&kind("halton", Some("permute")), 16, 1024, 5, 0).unwrap();
    assert!(ps.data.iter().all(|v| (0.0..1.0).contains(v)));
}

#[test]
fn jittered_grid_cmj_and_lhs_stratify() {
    for (nx, ny) in [(8u32, 8u32), (16, 4), (1, 32), (5, 7)] {
        for jitter in [false, true] {
            let k = if jitter {
                SamplerKind::Stratified {
                    strata: Some([nx, ny]),
                }
            } else {
                SamplerKind::Grid {
                    strata: Some([nx, ny]),
                }
            };
            let ps = points(&k, (nx * ny) as u64, 5, 3, 2).unwrap();
            for (a, b) in [(0, 1), (2, 3)] {
                let c = strata(&ps, a, b, nx as u64, ny as u64);
                assert!(c.pass, "{} {nx}x{ny} dims ({a},{b}): {c:?}", k.id());
            }
            // The odd last dimension is 1D-stratified into nx*ny intervals.
            assert!(latin(&ps, 4).pass, "{} 1D", k.id());
        }
        let cmj = points(
            &SamplerKind::Cmj {
                strata: Some([nx, ny]),
            },
            (nx * ny) as u64,
            4,
            8,
            1,
        )
        .unwrap();
        for (a, b) in [(0, 1), (2, 3)] {
            assert!(
                strata(&cmj, a, b, nx as u64, ny as u64).pass,
                "cmj cells {nx}x{ny}"
            );
            assert!(
                latin(&cmj, a).pass && latin(&cmj, b).pass,
                "cmj N-rooks {nx}x{ny}"
            );
        }
    }
    let lhs = points(&kind("lhs", None), 1000, 6, 4, 0).unwrap();
    for k in 0..6 {
        assert!(latin(&lhs, k).pass);
    }
    // Counter-check: independent points are not Latin (probability n!/n^n ~ 0).
    assert!(
        !latin(
            &points(&kind("independent", None), 100, 1, 4, 0).unwrap(),
            0
        )
        .pass
    );
}

#[test]
fn first_sobol_dimension_is_van_der_corput_and_base_2_reverses_bits() {
    let mut x = 0x9e37_79b9u32;
    let indices: Vec<u32> = (0..1u32 << 16)
        .chain((0..5000).map(|_| {
            x = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
            x
        }))
        .collect();
    for &i in &indices {
        let vdc = i.reverse_bits();
        assert_eq!(sobol_u32(0, i), vdc, "index {i}");
        assert_eq!(
            radical_inverse(0, i as u64),
            vdc as f64 / 4_294_967_296.0,
            "index {i}"
        );
    }
    let mut s = kind("sobol", Some("none")).build(1 << 16, 0).unwrap();
    for i in [0u32, 1, 2, 3, 12345, 65535] {
        s.start(UVec2::ZERO, i.into());
        assert_eq!(s.next_1d(), i.reverse_bits() as f64 / 4_294_967_296.0);
    }
}

#[test]
fn plain_halton_is_the_published_sequence() {
    // Halton (1960): x_k(i) = Phi_(p_k)(i). First points of bases 2, 3, 5.
    let expect = [
        [0.0, 0.0, 0.0],
        [1.0 / 2.0, 1.0 / 3.0, 1.0 / 5.0],
        [1.0 / 4.0, 2.0 / 3.0, 2.0 / 5.0],
        [3.0 / 4.0, 1.0 / 9.0, 3.0 / 5.0],
        [1.0 / 8.0, 4.0 / 9.0, 4.0 / 5.0],
        [5.0 / 8.0, 7.0 / 9.0, 1.0 / 25.0],
        [3.0 / 8.0, 2.0 / 9.0, 6.0 / 25.0],
        [7.0 / 8.0, 5.0 / 9.0, 11.0 / 25.0],
    ];
    let ps = points(&kind("halton", Some("none")), 8, 3, 99, 4).unwrap();
    for (i, e) in expect.iter().enumerate() {
        for (k, (&got, &want)) in ps.point(i).iter().zip(e).enumerate() {
            assert!((got - want).abs() < 1e-15, "point {i} dim {k}");
        }
    }
}

fn fixtures() -> serde_json::Value {
    let text = include_str!("fixtures/scipy_qmc.json");
    serde_json::from_str(text).unwrap()
}

#[test]
fn discrepancies_agree_with_scipy() {
    let f = fixtures();
    let sets = f["discrepancy"].as_array().unwrap();
    assert!(sets.len() >= 10);
    for s in sets {
        let dims = s["dims"].as_u64().unwrap() as usize;
        let data: Vec<f64> = s["points"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|p| {
                p.as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_u64().unwrap() as f64 / 4_294_967_296.0)
            })
            .collect();
        let ps = PointSet::new(dims, data);
        for (m, key) in [
            (Method::L2Star, "L2-star"),
            (Method::Centered, "CD"),
            (Method::WrapAround, "WD"),
            (Method::Mixture, "MD"),
        ] {
            let scipy = s[key].as_f64().unwrap();
            let exact = s["exact"][key].as_f64().unwrap();
            let got = discrepancy(&ps, m);
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
            // Ours is always within 1e-10 of the exact (rational-arithmetic) value.
            assert!(
                rel(got, exact) <= 1e-10,
                "{} {key}: {got} vs exact {exact}",
                s["name"]
            );
            if rel(scipy, exact) <= 0.5e-10 {
                assert!(
                    rel(got, scipy) <= 1e-10,
                    "{} {key}: {got} vs scipy {scipy} (rel {:.2e})",
                    s["name"],
                    rel(got, scipy)
                );
            } else {
                // SciPy's own cancellation error exceeds 1e-10 here (256 Sobol points, MD = 2.3e-5 from
                // O(1) terms): then we must be at least as close to the exact value as SciPy is.
                assert!(
                    rel(got, exact) <= rel(scipy, exact),
                    "{} {key}: scipy is closer to exact",
                    s["name"]
                );
            }
        }
    }
}

#[test]
fn unscrambled_sobol_and_halton_agree_with_scipy() {
    let f = fixtures();
    // SciPy lists Sobol points in Gray-code order: its row r is our point r ^ (r >> 1).
    let sob = &f["sobol"];
    for (r, row) in sob["points"].as_array().unwrap().iter().enumerate() {
        let g = (r ^ (r >> 1)) as u32;
        for (k, v) in row.as_array().unwrap().iter().enumerate() {
            assert_eq!(
                sobol_u32(k, g) as u64,
                v.as_u64().unwrap(),
                "row {r} dim {k}"
            );
        }
    }
    let hal = &f["halton"];
    let rows = hal["points"].as_array().unwrap();
    let ps = points(&kind("halton", Some("none")), rows.len() as u64, 12, 0, 0).unwrap();
    for (i, row) in rows.iter().enumerate() {
        for (k, v) in row.as_array().unwrap().iter().enumerate() {
            let e = v.as_f64().unwrap();
            assert!(
                (ps.point(i)[k] - e).abs() <= 4e-16,
                "point {i} dim {k}: {} vs {e}",
                ps.point(i)[k]
            );
        }
    }
}

/// Chi-square p-value of counts against a uniform expectation.
fn uniform_p(counts: &[u64]) -> f64 {
    let total: u64 = counts.iter().sum();
    let e = total as f64 / counts.len() as f64;
    let x2: f64 = counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
    ChiSquared::new((counts.len() - 1) as f64).unwrap().sf(x2)
}

#[test]
fn randomised_points_are_uniform_across_replicates() {
    // Point 0 and point 5 of 2048 replicates, dimensions 0..4, in 32 bins each: chi-square
    // uniformity per (sampler, point, dimension) at alpha = 1e-6 (9 samplers x 2 x 4 = 72 tests,
    // family-wise false-alarm rate 7.2e-5; fixed seeds, so the outcome is reproducible).
    let randomised = [
        kind("independent", None),
        kind("stratified", None),
        kind("lhs", None),
        kind("cmj", None),
        kind("halton", Some("offset")),
        kind("halton", Some("permute")),
        kind("halton", Some("owen")),
        kind("sobol", Some("xor")),
        kind("sobol", Some("owen")),
    ];
    for k in randomised {
        let mut counts = vec![[0u64; 32]; 8];
        for rep in 0..2048u32 {
            let ps = points(&k, 16, 4, 7, rep).unwrap();
            for (slot, &i) in [0usize, 5].iter().enumerate() {
                for d in 0..4 {
                    let x = ps.point(i)[d];
                    counts[slot * 4 + d][(x * 32.0) as usize] += 1;
                }
            }
        }
        for (t, c) in counts.iter().enumerate() {
            let p = uniform_p(c);
            assert!(
                p > 1e-6,
                "{} point {} dim {}: p = {p:.2e}",
                k.id(),
                [0, 5][t / 4],
                t % 4
            );
        }
    }
}

#[test]
fn randomised_qmc_beats_monte_carlo() {
    // Variance of the estimate of int x*y*z*w over [0,1]^4 (= 1/16) with 256 points over 64
    // replicates. The ratio is about N for Owen-scrambled Sobol (~1e-4 vs ~1e-2 relative); we require
    // a factor 10, which fails only if the scrambling is broken.
    let var = |k: &SamplerKind| {
        let est: Vec<f64> = (0..64)
            .map(|r| {
                let ps = points(k, 256, 4, 42, r).unwrap();
                ps.iter().map(|p| p.iter().product::<f64>()).sum::<f64>() / 256.0
            })
            .collect();
        let m = est.iter().sum::<f64>() / 64.0;
        assert!((m - 1.0 / 16.0).abs() < 0.01, "{} mean {m}", k.id());
        est.iter().map(|e| (e - m).powi(2)).sum::<f64>() / 63.0
    };
    let mc = var(&kind("independent", None));
    for k in [
        kind("sobol", Some("owen")),
        kind("halton", Some("permute")),
        kind("halton", Some("owen")),
    ] {
        let v = var(&k);
        assert!(
            v * 10.0 < mc,
            "{}: variance {v:.3e} vs independent {mc:.3e}",
            k.id()
        );
    }
}

#[test]
fn naive_two_engine_pattern_is_correlated() {
    // Engine 1 is exactly 2x engine 0 mod 2^31 - 1, so y = 2x mod 1 up to 2^-31.
    let ps = points(&kind("naive", None), 1000, 2, 1, 0).unwrap();
    for p in ps.iter() {
        let y = (2.0 * p[0]).fract();
        assert!(
            (p[1] - y).abs() < 1e-9 || (p[1] - y).abs() > 1.0 - 1e-9,
            "{p:?}"
        );
    }
    let same = points(&kind("naive", None), 1000, 2, 99, 5).unwrap();
    assert_eq!(ps, same, "seeds and replicates are ignored");
    assert!(
        discrepancy(&ps, Method::Centered)
            > 10.0
                * discrepancy(
                    &points(&kind("independent", None), 1000, 2, 1, 0).unwrap(),
                    Method::Centered
                )
    );
}

#[test]
fn bad_input_names_the_value_and_the_limit() {
    let e = SamplerKind::parse("halten", None, None).unwrap_err();
    assert!(
        e.to_string().contains("halten") && e.to_string().contains("halton"),
        "{e}"
    );
    let e = SamplerKind::parse("halton", Some("scramble"), None).unwrap_err();
    assert!(
        e.to_string().contains("scramble") && e.to_string().contains("owen"),
        "{e}"
    );
    let e = SamplerKind::parse("sobol", Some("permute"), None).unwrap_err();
    assert!(e.to_string().contains("xor"), "{e}");
    assert!(matches!(
        SamplerKind::parse("lhs", Some("owen"), None),
        Err(SamplerError::NoRandomize { .. })
    ));
    assert!(matches!(
        SamplerKind::parse("halton", None, Some([2, 2])),
        Err(SamplerError::NoStrata { .. })
    ));
    assert_eq!(
        points(&kind("sobol", None), 0, 2, 0, 0).unwrap_err(),
        SamplerError::ZeroPoints
    );
    assert_eq!(
        points(&kind("sobol", None), 4, 0, 0, 0).unwrap_err(),
        SamplerError::ZeroDims
    );
    let e = points(&kind("halton", None), 4, 1025, 0, 0).unwrap_err();
    assert!(
        e.to_string().contains("1025") && e.to_string().contains("1024"),
        "{e}"
    );
    let e = points(&kind("naive", None), 4, 65, 0, 0).unwrap_err();
    assert!(
        e.to_string().contains("65") && e.to_string().contains("64"),
        "{e}"
    );
    let e = points(
        &SamplerKind::Stratified {
            strata: Some([4, 4]),
        },
        20,
        2,
        0,
        0,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("20")
            && e.to_string().contains("4x4")
            && e.to_string().contains("16"),
        "{e}"
    );
    let e = points(&kind("stratified", None), 1000, 2, 0, 0).unwrap_err();
    assert!(
        e.to_string().contains("1000")
            && e.to_string().contains("961")
            && e.to_string().contains("1024"),
        "{e}"
    );
    let e = points(&kind("independent", None), 1 << 31, 1 << 10, 0, 0).unwrap_err();
    assert!(matches!(e, SamplerError::TooLarge { .. }), "{e}");
    let e = points(&kind("sobol", None), 1 << 33, 1, 0, 0).unwrap_err();
    assert!(
        e.to_string().contains("8589934592") && e.to_string().contains("4294967295"),
        "{e}"
    );
}

#[test]
fn constructors_validate() {
    use mcverify::sampler::{Cmj, Halton, Lhs, Naive, Sobol, Stratified};
    assert_eq!(
        Halton::new(0, HaltonRandomize::Owen, 1).unwrap_err(),
        SamplerError::ZeroPoints
    );
    assert_eq!(
        Sobol::new(0, SobolRandomize::Owen, 1).unwrap_err(),
        SamplerError::ZeroPoints
    );
    assert_eq!(Lhs::new(0, 1).unwrap_err(), SamplerError::ZeroPoints);
    assert_eq!(Naive::new(0).unwrap_err(), SamplerError::ZeroPoints);
    let e = Naive::new(u32::MAX).unwrap_err().to_string();
    assert!(e.contains("4294967295") && e.contains("2147483646"), "{e}");
    assert!(matches!(
        Stratified::new(0, 4, true, 1),
        Err(SamplerError::ZeroStrata { .. })
    ));
    let e = Stratified::new(65536, 65536, true, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("4294967296") && e.contains("4294967295"), "{e}");
    assert!(matches!(
        Cmj::new(3, 0, 1),
        Err(SamplerError::ZeroStrata { .. })
    ));
    assert!(
        Sobol::new(u32::MAX, SobolRandomize::Owen, 1).is_ok(),
        "2^32 - 1 samples are fine"
    );
}

#[test]
fn digit_periods_are_documented_limits() {
    for dim in [0usize, 1, 63, 255, 1023] {
        let b = radical_inverse::base(dim);
        // Index period b^n_b > 2^38, so 2^32 sample indices (plus an offset below 2^32) never wrap.
        assert!(b.period > 1 << 38);
    }
}

#[test]
fn high_halton_pairs_are_fixed_by_permutations_and_owen_not_by_offsets() {
    // Worst 2D projection (CD^2) of 512 points in 32 dimensions. Measured: none 9.3e-3,
    // offset 8.7e-3, permute 2.5e-4, owen 3.8e-4, independent 2.1e-3 (deterministic: fixed seed).
    use mcverify::stats::projection::{pairwise, worst};
    let w = |r: &str| {
        let ps = points(&kind("halton", Some(r)), 512, 32, 7, 0).unwrap();
        worst(&pairwise(&ps, Method::Centered)).unwrap().value
    };
    let (none, offset, permute, owen) = (w("none"), w("offset"), w("permute"), w("owen"));
    assert!(
        none > 10.0 * permute && none > 10.0 * owen,
        "none {none} permute {permute} owen {owen}"
    );
    assert!(offset > 10.0 * permute, "offset {offset} permute {permute}");
}

#[test]
fn neighbouring_pixels_and_dimensions_are_uncorrelated() {
    // What decorrelation must mean for a renderer: the *estimates* of neighbouring pixels are
    // uncorrelated. 1000 pixel pairs ((2q, 0), (2q+1, 0)), each estimating the integral of
    // f(x, y, z) = x y + z^2 with 64 samples; Pearson r of the paired errors has sd 1/sqrt(1000)
    // under independence, and |r| < 6 sd = 0.19 has a false-alarm rate of 2e-9 (fixed seeds).
    // (Within one realisation, the sample sequences of two pixels scrambled by digit permutations
    // are related digit by digit, e.g. by an XOR in base 2; that is inherent to per-pixel
    // scrambling and harmless because the scrambles, hence the estimates, are independent.)
    fn corr(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    }
    let estimate = |k: &SamplerKind, pixel: u32| {
        let ps = points(k, 64, 3, 31, pixel).unwrap();
        ps.iter().map(|p| p[0] * p[1] + p[2] * p[2]).sum::<f64>() / 64.0
    };
    for k in [
        kind("independent", None),
        kind("stratified", None),
        kind("lhs", None),
        kind("cmj", None),
        kind("halton", Some("offset")),
        kind("halton", Some("permute")),
        kind("halton", Some("owen")),
        kind("sobol", Some("xor")),
        kind("sobol", Some("owen")),
    ] {
        let even: Vec<f64> = (0..1000).map(|q| estimate(&k, 2 * q)).collect();
        let odd: Vec<f64> = (0..1000).map(|q| estimate(&k, 2 * q + 1)).collect();
        let r = corr(&even, &odd);
        assert!(
            r.abs() < 0.19,
            "{}: neighbouring pixel estimates r = {r}",
            k.id()
        );
        // Dimensions 0 and 2 of one pixel's 4096 points (2 starts the second 2D pair): sd 1/64.
        let ps = points(&k, 4096, 3, 31, 0).unwrap();
        let col = |d: usize| ps.iter().map(|p| p[d]).collect::<Vec<f64>>();
        let r = corr(&col(0), &col(2));
        assert!(r.abs() < 0.094, "{}: dims 0 and 2 r = {r}", k.id());
    }
    // The naive pattern gives every pixel the same samples: r = 1.
    let k = kind("naive", None);
    let even: Vec<f64> = (0..100).map(|q| estimate(&k, 2 * q)).collect();
    let odd: Vec<f64> = (0..100).map(|q| estimate(&k, 2 * q + 1)).collect();
    assert_eq!(even, odd);
}
