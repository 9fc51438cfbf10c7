//! Tests of the agreement check on synthetic renders with known variance: the null rate, a
//! regional and a global bias, the grey-image count.

use super::*;
use crate::render::integrator::blocks::Sums;
use glam::DVec3;
use rand::Rng;

/// A synthetic render: pixel (x, y) has the true colour `mu(x, y) * (1 + bias(x, y))` and
/// `spp` Gaussian samples of per-channel sd `k * mu` whose channels share a common factor
/// (correlation 0.8, so `Var(Y)` needs the covariance), summed as the renderer sums them.
struct Synth {
    image: Image,
    variance: Image,
    luminance_variance: Vec<f64>,
    dof: f64,
}

impl Synth {
    fn estimate(&self) -> Estimate<'_> {
        Estimate {
            image: &self.image,
            variance: &self.variance,
            luminance_variance: &self.luminance_variance,
            dof: self.dof,
        }
    }
}

fn mu(x: u32, y: u32, grey: bool) -> DVec3 {
    let u = |c: u64| crate::rng::u64_to_unit(crate::rng::key(7, "synth-mu", c));
    let i = (y as u64) << 20 | x as u64;
    if grey {
        DVec3::splat(0.1 + 0.8 * u(3 * i))
    } else {
        DVec3::new(u(3 * i), u(3 * i + 1), u(3 * i + 2)) * 0.8 + DVec3::splat(0.1)
    }
}

fn synth(
    seed: u64,
    size: u32,
    spp: u32,
    k: f64,
    grey: bool,
    bias: impl Fn(u32, u32) -> f64,
) -> Synth {
    let mut rng = crate::rng::stream(seed, "synth-agreement", 0);
    let mut normal = || {
        // Box-Muller: one of the pair is enough here.
        let u1 = 1.0 - crate::rng::u64_to_unit(rng.next_u64());
        let u2 = crate::rng::u64_to_unit(rng.next_u64());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let (mut image, mut variance) = (Image::new(size, size), Image::new(size, size));
    let mut luminance_variance = vec![0.0; (size * size) as usize];
    let rho: f64 = 0.8;
    for y in 0..size {
        for x in 0..size {
            let m = mu(x, y, grey);
            let centre = m * (1.0 + bias(x, y));
            let mut s = Sums::default();
            for _ in 0..spp {
                let g0 = normal();
                let g = if grey {
                    DVec3::splat(g0)
                } else {
                    let r = (1.0 - rho * rho).sqrt();
                    DVec3::new(
                        rho * g0 + r * normal(),
                        rho * g0 + r * normal(),
                        rho * g0 + r * normal(),
                    )
                };
                let v = centre + k * m * g;
                s.s1 += v;
                s.s2 += v * v;
                s.sy2 += luminance(v).powi(2);
            }
            let i = (y * size + x) as usize;
            (image.data[i], variance.data[i]) = s.mean_variance(spp);
            luminance_variance[i] = s.luminance_variance(spp);
        }
    }
    Synth {
        image,
        variance,
        luminance_variance,
        dof: (spp - 1) as f64,
    }
}

/// The former check (per-channel z, fixed bounds), to show what it let through.
fn old_failures(a: &Synth, b: &Image, factor: f64) -> usize {
    let mut zs = Vec::new();
    for i in 0..a.image.data.len() {
        for c in 0..3 {
            let v = a.variance.data[i][c] * (1.0 + factor);
            zs.push((a.image.data[i][c] - b.data[i][c]) / v.sqrt());
        }
    }
    let n = zs.len() as f64;
    let z2 = zs.iter().map(|z| z * z).sum::<f64>() / n;
    let mut abs: Vec<f64> = zs.iter().map(|z| z.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let g4 = abs.iter().filter(|&&z| z > 4.0).count() as f64 / n;
    let rel = a.image.mean() / b.mean() - DVec3::ONE;
    [
        !(0.8..1.3).contains(&z2),
        !(0.6..0.75).contains(&abs[abs.len() / 2]),
        !(g4 < 0.003),
        rel.abs().max_element() >= 0.005,
    ]
    .iter()
    .filter(|&&f| f)
    .count()
}

/// 200 null pairs at 64 x 64 and 16 spp (15 degrees of freedom: a normal reference would put
/// E[z^2] at 1 instead of 15/13 and reject nearly always): half against an independent
/// estimate with its own variances (Welch), half against an image of 64 spp whose variance is
/// ours scaled by 1/4. The check's family rate is 1e-3, so more than 3 rejections in 200 has
/// probability 6.5e-5; the p-values of gates (a) and (b) are calibrated: the count below 0.1
/// passes a two-sided binomial test at 1e-3 each (false-alarm rate of this test < 2.1e-3).
/// Measured: 2 of 200 rejected (both by (b) and (e) at |z| ~ 4 against the scaled image;
/// P(>= 2) = 0.018 at the stated rate), 28 and 26 p-values below 0.1 (20 expected).
#[test]
fn null_pairs_reject_at_their_stated_rate() {
    let none = |_: u32, _: u32| 0.0;
    let (mut rejected, mut low_a, mut low_b) = (0u64, 0u64, 0u64);
    for pair in 0..200u64 {
        let a = synth(2 * pair, 64, 16, 0.5, false, none);
        let ag = if pair % 2 == 0 {
            let b = synth(2 * pair + 1, 64, 16, 0.5, false, none);
            agreement(&a.estimate(), &Other::Own(b.estimate()))
        } else {
            let b = synth(2 * pair + 1, 64, 64, 0.5, false, none);
            let ag = agreement(
                &a.estimate(),
                &Other::Scaled {
                    image: &b.image,
                    factor: 0.25,
                },
            );
            assert!((ag.z2_expected - 15.0 / 13.0).abs() < 1e-12);
            ag
        };
        assert_eq!(ag.n, 4096);
        rejected += !ag.failures().is_empty() as u64;
        low_a += (ag.z2_p < 0.1) as u64;
        low_b += (normal_p(ag.bias_z) < 0.1) as u64;
    }
    assert!(rejected <= 3, "{rejected} of 200 null pairs rejected");
    for (what, k) in [("(a)", low_a), ("(b)", low_b)] {
        let p = crate::stats::binomial_two_sided(k, 200, 0.1).unwrap();
        assert!(
            p > 1e-3,
            "gate {what}: {k} of 200 p-values below 0.1 (p = {p:.1e})"
        );
    }
}

/// A 4 % bias over 20 x 20 pixels (9.8 % of a 64 x 64 image) whose pixel means have a relative
/// sd of 4 % (spp 64 against a 1024-spp image, variance scaled by 1/16): the former bounds pass
/// it, the tile test rejects it and names a tile inside the region.
#[test]
fn a_regional_bias_is_rejected_by_the_tile_test() {
    let region = |x: u32, y: u32| {
        if (8..28).contains(&x) && (8..28).contains(&y) {
            0.04
        } else {
            0.0
        }
    };
    let a = synth(11, 64, 64, 0.32, false, region);
    let b = synth(12, 64, 1024, 0.32, false, |_, _| 0.0);
    assert_eq!(old_failures(&a, &b.image, 1.0 / 16.0), 0);
    let ag = agreement(
        &a.estimate(),
        &Other::Scaled {
            image: &b.image,
            factor: 1.0 / 16.0,
        },
    );
    let f = ag.failures();
    let tile = f
        .iter()
        .find(|s| s.starts_with("(c) tile"))
        .expect("tile gate");
    let t = ag.worst_tile.as_ref().unwrap();
    assert!(
        (1..=3).contains(&t.tile[0]) && (1..=3).contains(&t.tile[1]),
        "{tile}"
    );
    assert!(tile.contains(&format!("tile ({}, {})", t.tile[0], t.tile[1])));
}

/// A 0.5 % bias over the whole of a 256 x 256 image whose pixel means have a relative sd of
/// 5 % (0.1 sd per pixel, 25.6 sd over 65536 pixels): the global-bias gate rejects it.
#[test]
fn a_small_global_bias_is_rejected_by_the_mean_z_gate() {
    let k = 0.05 * 8f64.sqrt();
    let a = synth(21, 256, 8, k, false, |_, _| 0.005);
    let b = synth(22, 256, 128, k, false, |_, _| 0.0);
    let ag = agreement(
        &a.estimate(),
        &Other::Scaled {
            image: &b.image,
            factor: 1.0 / 16.0,
        },
    );
    let f = ag.failures();
    assert!(f.iter().any(|s| s.starts_with("(b) global bias")), "{f:?}");
    assert!(ag.bias_z > 15.0, "{}", ag.bias_z);
}

/// A grey image gives one z per pixel (not three), and its luminance variance is its channel
/// variance.
#[test]
fn a_grey_image_counts_each_pixel_once() {
    let a = synth(31, 16, 32, 0.3, true, |_, _| 0.0);
    let b = synth(32, 16, 32, 0.3, true, |_, _| 0.0);
    for (v, y) in a.variance.data.iter().zip(&a.luminance_variance) {
        assert!((v.x - y).abs() <= 1e-12 * v.x, "{v} {y}");
    }
    let ag = agreement(&a.estimate(), &Other::Own(b.estimate()));
    assert_eq!(ag.n, 256);
    assert_eq!(ag.tiles, [8, 8]);
    assert_eq!(ag.worst_tile.as_ref().unwrap().n, 4);
}

/// Zero-variance pixels stay out of z; too few degrees of freedom is a named failure.
#[test]
fn zero_variance_and_low_dof_are_named() {
    let a = synth(41, 8, 4, 0.3, false, |_, _| 0.0);
    let b = Other::Scaled {
        image: &a.image,
        factor: 1.0,
    };
    let ag = agreement(&a.estimate(), &b);
    assert!(ag.failures().iter().any(|s| s.contains("<= 4 degrees")));
    let zero = Synth {
        image: a.image.clone(),
        variance: Image::new(8, 8),
        luminance_variance: vec![0.0; 64],
        dof: 3.0,
    };
    let ag = agreement(
        &zero.estimate(),
        &Other::Scaled {
            image: &a.image,
            factor: 0.1,
        },
    );
    assert_eq!((ag.n, ag.zero_variance_pixels), (0, 64));
    assert!(ag.failures()[0].contains("no pixel"));
}

/// The Student-t reference of gate (a) at low spp: 200 null pairs at 64 x 64 and 8 spp (7 degrees
/// of freedom: `E[z^2] = 7/5`, `Var(z^2) = 7.84`, a heavy-tailed z^2 whose mean the scaled
/// chi-square must still bound), each against a 32-spp image of the same Gaussian estimator whose
/// variance is ours scaled by 1/4, so z is exactly t_7. Gate (a) rejects at level about 2e-4:
/// more than 2 rejections in 200 has probability 1.1e-5 at that rate; its p-values are calibrated:
/// the counts below 0.1 and below 0.02 pass two-sided binomial tests at 1e-3 each (false-alarm
/// rate of this test < 2.1e-3). Seeds fixed before the run.
#[test]
fn the_t_reference_holds_its_level_at_8_spp() {
    let none = |_: u32, _: u32| 0.0;
    let (mut rejected, mut below_10, mut below_2) = (0u64, 0u64, 0u64);
    for pair in 0..200u64 {
        let a = synth(9000 + 2 * pair, 64, 8, 0.5, false, none);
        let b = synth(9001 + 2 * pair, 64, 32, 0.5, false, none);
        let ag = agreement(
            &a.estimate(),
            &Other::Scaled {
                image: &b.image,
                factor: 0.25,
            },
        );
        assert!((ag.z2_expected - 7.0 / 5.0).abs() < 1e-12);
        rejected += ag.failures().iter().any(|s| s.starts_with("(a)")) as u64;
        below_10 += (ag.z2_p < 0.1) as u64;
        below_2 += (ag.z2_p < 0.02) as u64;
    }
    assert!(
        rejected <= 2,
        "gate (a) rejected {rejected} of 200 null pairs"
    );
    for (level, k) in [(0.1, below_10), (0.02, below_2)] {
        let p = crate::stats::binomial_two_sided(k, 200, level).unwrap();
        assert!(
            p > 1e-3,
            "{k} of 200 gate-(a) p-values below {level} (p = {p:.1e})"
        );
    }
}
