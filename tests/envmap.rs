//! The environment-map sampler: the procedural map and a user's map misaligned with the grid pass
//! the chi-square harness at the default grid and fixed seeds,
//! its pdf integrates to 1 and its inverse round-trips, bad maps are errors naming the texel, a
//! user's EXR map is read into the same sampler, and each planted env-map bug is rejected by
//! `test_warp` for the reason its defect implies.

use glam::{DVec2, DVec3};
use mcverify::stats::chi2::{Config, sidak, test_warp};
use mcverify::warp::{EnvMap, EnvMapError, Warp, planted};

/// The correct procedural map at the DEFAULT grid (101 x 50 cells: 101 is not a multiple of the
/// map's 64 columns, so most cells hold a column jump, which the lat-long support piece cuts),
/// three seeds x N = 10^6 and 10^7, each at alpha = Sidak(1 %, 6): the family of six tests
/// false-alarms with probability exactly 1 - (1 - alpha)^6 = 1 %; seeds and sizes fixed up front.
/// Before the columns were declared, this map's integral came out 1.0015 here (a rejection).
#[test]
fn the_procedural_map_passes_at_the_default_grid() {
    let m = EnvMap::procedural();
    let alpha = sidak(0.01, 6);
    for samples in [1_000_000, 10_000_000] {
        for seed in [1, 2, 3] {
            let o = test_warp(
                &m,
                &Config {
                    seed,
                    alpha,
                    samples,
                    keep_points: 0,
                    ..Config::default()
                },
            )
            .unwrap();
            assert!(o.accepted, "N = {samples} seed {seed}: {}", o.reason);
            let i = o.pdf_integral.unwrap();
            assert!((i - 1.0).abs() < 1e-9, "integral {i}");
            assert!(o.max_inverse_error.unwrap() < 1e-6);
        }
    }
}

/// A user's map whose texel columns divide neither the default grid's 101 phi cells nor its 50
/// z cells (37 x 19 texels of an uneven, bright-spotted luminance), at the default grid and N,
/// seeds 1..=3 at alpha = Sidak(1 %, 3) (family false-alarm rate 1 %, seeds fixed up front).
#[test]
fn a_user_map_misaligned_with_the_grid_passes() {
    let (w, h) = (37, 19);
    let lum: Vec<f64> = (0..w * h)
        .map(|k| {
            let (x, y) = (k % w, k / w);
            let spot = if (x, y) == (11, 4) || (x, y) == (30, 13) {
                300.0
            } else {
                0.0
            };
            0.05 + ((7 * x + 3 * y + x * y) % 13) as f64 + spot
        })
        .collect();
    let m = EnvMap::from_luminance("user", w, h, &lum).unwrap();
    let alpha = sidak(0.01, 3);
    for seed in [1, 2, 3] {
        let o = test_warp(
            &m,
            &Config {
                seed,
                alpha,
                keep_points: 0,
                ..Config::default()
            },
        )
        .unwrap();
        assert!(o.accepted, "seed {seed}: {}", o.reason);
        let i = o.pdf_integral.unwrap();
        assert!((i - 1.0).abs() < 1e-9, "integral {i}");
    }
}

#[test]
fn pdf_matches_the_table_and_the_inverse_round_trips() {
    let m = EnvMap::procedural();
    let (w, h) = m.size();
    // At a texel centre the pdf is p(x, y) / (2 pi^2 sin theta) with p = T / mean(T).
    let (i, j) = (10, 5);
    let c = DVec2::new((i as f64 + 0.5) / w as f64, (j as f64 + 0.5) / h as f64);
    let d = EnvMap::square_to_direction(c);
    let z = m.z_edges();
    let s = (z[j] - z[j + 1]) * h as f64 / std::f64::consts::PI;
    let expect = m.texel(i, j) * s
        / m.distribution().integral()
        / (2.0 * std::f64::consts::PI.powi(2) * (std::f64::consts::PI * c.y).sin());
    assert!((m.pdf(d) - expect).abs() <= 1e-12 * expect);
    for k in 0..1000 {
        let u = DVec2::new(
            (k as f64 * 0.618_034) % 1.0,
            (k as f64 * 0.414_213 + 0.01) % 1.0,
        );
        let back = m.inverse(m.sample(u)).unwrap();
        assert!((back - u).abs().max_element() < 1e-9, "{u} -> {back}");
    }
    // The support is one lat-long piece: the rows' edges ascending from -1 to 1, W sectors.
    let mcverify::warp::Support::Sphere(pieces) = m.support() else {
        panic!("spherical support")
    };
    let [mcverify::warp::SphericalPiece::LatLong { z_edges, phi_cells }] = &pieces[..] else {
        panic!("one lat-long piece: {pieces:?}")
    };
    assert_eq!((z_edges.len(), *phi_cells as usize), (h + 1, w));
    assert_eq!((z_edges[0], z_edges[h]), (-1.0, 1.0));
    assert!(z_edges.iter().rev().eq(z.iter()));
    assert!(m.support().validate().is_ok());
}

#[test]
fn bad_texels_are_errors_naming_the_texel() {
    let mut lum = vec![1.0; 8 * 4];
    lum[2 * 8 + 5] = 0.0;
    let e = EnvMap::from_luminance("t", 8, 4, &lum).unwrap_err();
    assert!(matches!(e, EnvMapError::Texel { x: 5, y: 2, .. }), "{e}");
    assert!(e.to_string().contains("(x = 5, y = 2)"), "{e}");
    lum[2 * 8 + 5] = f64::NAN;
    assert!(EnvMap::from_luminance("t", 8, 4, &lum).is_err());
    let mut rgb = vec![DVec3::ONE; 8 * 4];
    rgb[7] = DVec3::new(1.0, -0.5, 1.0);
    let e = EnvMap::from_rgb("t", 8, 4, &rgb).unwrap_err();
    assert!(
        e.to_string().contains("(x = 7, y = 0) has green -0.5"),
        "{e}"
    );
    let e = EnvMap::from_luminance("t", 8, 4, &[1.0; 31]).unwrap_err();
    assert!(e.to_string().contains("exactly width * height"), "{e}");
    let e = EnvMap::from_luminance("t", 0, 4, &[]).unwrap_err();
    assert!(e.to_string().contains(">= 1"), "{e}");
    let e = EnvMap::read_exr(std::path::Path::new("/nonexistent/map.exr")).unwrap_err();
    assert!(e.to_string().contains("not found"), "{e}");
}

#[test]
fn an_exr_map_is_read_into_the_same_sampler() {
    let dir = std::env::temp_dir().join(format!("mcverify-envmap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sky.exr");
    let (w, h) = (16usize, 8usize);
    let lum = mcverify::warp::procedural_luminance(w, h);
    // Grey texels (R = G = B = L, luminance L up to the f32 rounding of the file).
    exr::prelude::write_rgb_file(&path, w, h, |x, y| {
        let l = lum[y * w + x] as f32;
        (l, l, l)
    })
    .unwrap();
    let m = EnvMap::read_exr(&path).unwrap();
    assert_eq!(m.size(), (w, h));
    assert_eq!(m.name(), "envmap(exr:sky.exr 16x8)");
    for (k, l) in lum.iter().enumerate() {
        let t = m.texel(k % w, k / w);
        assert!((t - l).abs() <= 1e-6 * l, "{k}: {t} vs {l}");
    }
    // At the default grid (alpha 1 %, seed 1 fixed up front).
    let o = test_warp(
        &m,
        &Config {
            seed: 1,
            keep_points: 0,
            ..Config::default()
        },
    )
    .unwrap();
    assert!(o.accepted, "{}", o.reason);
    // A black texel in the file is an error naming it.
    exr::prelude::write_rgb_file(&path, w, h, |x, y| {
        if (x, y) == (3, 6) {
            (0.0, 0.0, 0.0)
        } else {
            (1.0, 1.0, 1.0)
        }
    })
    .unwrap();
    let e = EnvMap::read_exr(&path).unwrap_err();
    assert!(
        e.to_string().contains("(x = 3, y = 6) has luminance 0"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Each planted env-map bug, through `test_warp` at seeds 0..4, the default N and the default
/// grid (the gate's): rejected, and for the reason its defect implies (see `planted::envmap_bugs` for why each check sees it).
#[test]
fn planted_envmap_bugs_are_rejected_for_their_reason() {
    const JACOBIAN: &str = "|det DT(u)| =";
    const INTEGRAL: &str = "integrates to";
    let expected = [
        ("planted_envmap_table_missing_sin", JACOBIAN),
        ("planted_envmap_pdf_missing_sin", INTEGRAL),
        ("planted_envmap_half_texel_offset", JACOBIAN),
        ("planted_envmap_flipped_v", JACOBIAN),
    ];
    let bugs = planted::envmap_bugs();
    assert_eq!(bugs.len(), expected.len());
    let mut wrong = Vec::new();
    for (bug, (id, why)) in bugs.iter().zip(expected) {
        assert_eq!(bug.id, id);
        for seed in 0..4 {
            let o = test_warp(
                bug,
                &Config {
                    seed,
                    keep_points: 0,
                    ..Config::default()
                },
            )
            .unwrap();
            if o.accepted || !o.reason.contains(why) {
                wrong.push(format!(
                    "{id} seed {seed}: expected '{why}', got {}",
                    o.reason
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}
