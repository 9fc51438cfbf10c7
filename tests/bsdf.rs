//! The BSDF adapter end to end: every shipped model passes the whole adapter over its sweep at
//! fixed seeds, every planted bug is rejected for the reason its defect implies, and bad input
//! of every kind is a rejection with a reason, never a panic. Sizes and seeds were fixed before
//! the first run.

use glam::{DVec2, DVec3};
use mcverify::bsdf::{self, Bsdf, BsdfSample, Lambertian, Lobes, planted::planted};
use mcverify::check::bsdf::{BsdfConfig, Check, direction_at, test_bsdf, test_bsdf_at};
use mcverify::stats::chi2::{Config, sidak};
use mcverify::warp::BeckmannVisible;

/// The settings of the model tests: 500k returned samples per direction for the chi-square
/// test, 100k through the pointwise checks, family-wise false-alarm rate 1 % per model sweep.
fn cfg(seed: u64) -> BsdfConfig {
    BsdfConfig {
        samples: 500_000,
        checks: 100_000,
        seed,
        ..BsdfConfig::default()
    }
}

/// The new Beckmann visible-normal warp follows its density (isotropic and anisotropic, normal
/// to grazing), by the warp harness's own exact test at 10^6 samples, alpha = 1 % Sidak over
/// the 6 tests.
#[test]
fn beckmann_visible_normals_follow_their_density() {
    let alpha = sidak(0.01, 6);
    for (ax, ay) in [(0.3, 0.3), (0.15, 0.6)] {
        for theta in [0.0, 45.0, 80.0] {
            let w = BeckmannVisible::new(direction_at(theta), ax, ay).unwrap();
            let out = mcverify::check::test_warp(
                &w,
                &Config {
                    seed: 3,
                    alpha,
                    ..Config::default()
                },
            )
            .unwrap();
            assert!(out.accepted, "{}: {}", out.name, out.reason);
        }
    }
}

/// Every shipped model passes every check at every direction of its sweep, at seed 1; the
/// probability that a correct model fails is at most 1 % per model (the sweep's family-wise
/// rate). Prints the furnace albedos and the time per direction.
#[test]
fn every_shipped_model_passes_the_adapter() {
    let mut failures = Vec::new();
    for m in bsdf::shipped() {
        let t = std::time::Instant::now();
        let out = test_bsdf(m.as_ref(), &cfg(1)).unwrap();
        eprintln!(
            "{} ({:.1} s): {}",
            out.name,
            t.elapsed().as_secs_f64(),
            out.reason
        );
        for o in &out.incident {
            let f = o.furnace.as_ref();
            eprintln!(
                "  theta_i = {:6.1}: {:5.2} s, pdf integral {:.6}, returned {:.6}, chi2 p = {:.3}, albedo {:.6} (mean weight {:.6} +- {:.1e})",
                o.theta_deg,
                o.seconds,
                o.pdf_integral.unwrap_or(f64::NAN),
                o.returned_fraction.unwrap_or(f64::NAN),
                o.chi2.as_ref().and_then(|c| c.p_value).unwrap_or(f64::NAN),
                f.map_or(f64::NAN, |f| f.cubature),
                f.map_or(f64::NAN, |f| f.mean_weight),
                f.map_or(f64::NAN, |f| f.standard_error),
            );
        }
        for o in out.incident.iter().filter_map(|o| o.chi2.as_ref()) {
            if o.unconverged_cells > 0 {
                eprintln!("  {}: {} unconverged cells", o.name, o.unconverged_cells);
            }
        }
        assert_eq!(out.alpha, sidak(0.01, out.tests));
        assert_eq!(out.tests, 3 * out.incident.len());
        if !out.passed {
            failures.push(format!("{}: {}", out.name, out.reason));
        }
        // The lossless model's albedo is 1; every albedo is at most 1.
        for o in &out.incident {
            if let Some(f) = &o.furnace {
                assert!(f.cubature <= 1.0 + 1e-6, "{}: {}", out.name, f.cubature);
                if m.lossless() {
                    assert!((f.cubature - 1.0).abs() < 1e-6);
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Each planted bug is rejected, at each of seeds 0..3, by the check its defect implies (the
/// same code path as the shipped models; 200k samples per direction).
#[test]
fn every_planted_bug_is_rejected_for_its_own_reason() {
    let mut wrong = Vec::new();
    for p in planted() {
        for seed in 0..3 {
            let out = test_bsdf(
                p.bsdf.as_ref(),
                &BsdfConfig {
                    samples: 200_000,
                    checks: 50_000,
                    seed,
                    ..BsdfConfig::default()
                },
            )
            .unwrap();
            if seed == 0 {
                eprintln!("{} -> {}", p.defect, out.reason);
            }
            let got = out.check.map(Check::name);
            if out.passed || got != Some(p.check) || !out.reason.starts_with(p.check) {
                wrong.push(format!(
                    "{} (seed {seed}): expected `{}`, got {got:?}: {}",
                    p.defect, p.check, out.reason
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// A model built from closures, for the bad-input tests.
struct Custom<S, E, P> {
    sample: S,
    eval: E,
    pdf: P,
    lobes: Lobes,
}

impl<S, E, P> Bsdf for Custom<S, E, P>
where
    S: Fn(DVec3, f64, DVec2) -> Option<BsdfSample> + Send + Sync,
    E: Fn(DVec3, DVec3) -> f64 + Send + Sync,
    P: Fn(DVec3, DVec3) -> f64 + Send + Sync,
{
    fn name(&self) -> String {
        "custom".into()
    }
    fn sample(&self, wi: DVec3, u_lobe: f64, u: DVec2) -> Option<BsdfSample> {
        (self.sample)(wi, u_lobe, u)
    }
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        (self.eval)(wi, wo)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        (self.pdf)(wi, wo)
    }
    fn lobes(&self) -> Lobes {
        self.lobes
    }
    fn reciprocal(&self) -> bool {
        true
    }
    fn lossless(&self) -> bool {
        false
    }
}

fn small() -> BsdfConfig {
    BsdfConfig {
        samples: 50_000,
        checks: 10_000,
        ..BsdfConfig::default()
    }
}

fn lambert() -> Lambertian {
    Lambertian { albedo: 0.5 }
}

/// Bad incident directions and misbehaving models are rejections with the check and the place
/// named, never panics.
#[test]
fn bad_input_is_a_reason_not_a_crash() {
    let run = |b: &dyn Bsdf, wi: DVec3| test_bsdf_at(b, &[wi], &small()).unwrap();
    let l = lambert();
    for (wi, words) in [
        (DVec3::NAN, "not a finite unit direction"),
        (DVec3::new(0.0, 0.0, 2.0), "not a finite unit direction"),
        (DVec3::X, "horizon"),
        (
            -DVec3::Z,
            "below the surface of a model without transmission",
        ),
    ] {
        let out = run(&l, wi);
        assert_eq!(out.check, Some(Check::Input), "{}", out.reason);
        assert!(out.reason.contains(words), "{}", out.reason);
    }
    let ok_sample = |wi: DVec3, a: f64, u: DVec2| l.sample(wi, a, u);
    let ev = |wi: DVec3, wo: DVec3| l.eval(wi, wo);
    let pd = |wi: DVec3, wo: DVec3| l.pdf(wi, wo);
    // A reflection model whose sample lands below the surface.
    let below = Custom {
        sample: |wi: DVec3, a: f64, u: DVec2| {
            l.sample(wi, a, u).map(|s| BsdfSample {
                wo: DVec3::new(s.wo.x, s.wo.y, -s.wo.z),
                ..s
            })
        },
        eval: ev,
        pdf: pd,
        lobes: Lobes::REFLECTION,
    };
    let out = run(&below, DVec3::Z);
    assert_eq!(out.check, Some(Check::Sample), "{}", out.reason);
    assert!(out.reason.contains("other side") && out.reason.contains("wo = ("));
    // NaN and negative densities, found pointwise.
    for bad in [f64::NAN, -1.0] {
        let m = Custom {
            sample: ok_sample,
            eval: ev,
            pdf: move |wi: DVec3, wo: DVec3| if wo.z > 0.9 { bad } else { l.pdf(wi, wo) },
            lobes: Lobes::REFLECTION,
        };
        let out = run(&m, DVec3::Z);
        assert_eq!(out.check, Some(Check::Values), "{}", out.reason);
        assert!(
            out.reason.contains(&format!("pdf(wi, wo) = {bad}")),
            "{}",
            out.reason
        );
    }
    // A sample whose pdf is 0, and one whose weight is infinite.
    for (pdf, weight, words) in [
        (0.0, 0.5, "pdf is 0"),
        (1.0, f64::INFINITY, "weight is inf"),
    ] {
        let m = Custom {
            sample: move |wi: DVec3, a: f64, u: DVec2| {
                l.sample(wi, a, u).map(|s| BsdfSample { pdf, weight, ..s })
            },
            eval: ev,
            pdf: pd,
            lobes: Lobes::REFLECTION,
        };
        let out = run(&m, DVec3::Z);
        assert_eq!(out.check, Some(Check::Sample), "{}", out.reason);
        assert!(out.reason.contains(words), "{}", out.reason);
    }
    // A NaN direction from sample.
    let m = Custom {
        sample: |_: DVec3, _: f64, _: DVec2| {
            Some(BsdfSample {
                wo: DVec3::NAN,
                pdf: 1.0,
                weight: 1.0,
            })
        },
        eval: ev,
        pdf: pd,
        lobes: Lobes::REFLECTION,
    };
    assert_eq!(run(&m, DVec3::Z).check, Some(Check::Sample));
    // A model that panics in eval.
    let m = Custom {
        sample: ok_sample,
        eval: |_: DVec3, _: DVec3| -> f64 { panic!("eval exploded") },
        pdf: pd,
        lobes: Lobes::REFLECTION,
    };
    let out = run(&m, DVec3::Z);
    assert_eq!(out.check, Some(Check::Panic), "{}", out.reason);
    assert!(out.reason.contains("eval exploded"));
    // A pdf positive outside the declared support (the horizon), with eval zero there.
    let m = Custom {
        sample: ok_sample,
        eval: ev,
        pdf: |wi: DVec3, wo: DVec3| if wo.z < -0.5 { 0.1 } else { l.pdf(wi, wo) },
        lobes: Lobes::REFLECTION,
    };
    let out = run(&m, DVec3::Z);
    assert_eq!(out.check, Some(Check::Support), "{}", out.reason);
    // A sampler that never returns a direction.
    let m = Custom {
        sample: |_: DVec3, _: f64, _: DVec2| None,
        eval: ev,
        pdf: pd,
        lobes: Lobes::REFLECTION,
    };
    let out = run(&m, DVec3::Z);
    assert_eq!(out.check, Some(Check::Distribution), "{}", out.reason);
    assert!(
        out.reason.contains("for 0 of 10000 draws"),
        "{}",
        out.reason
    );
    // Bad settings are errors.
    let bad = BsdfConfig {
        family_alpha: 0.0,
        ..small()
    };
    assert!(test_bsdf_at(&l, &[DVec3::Z], &bad).is_err());
}

/// The same seed gives the same outcome; another seed other samples.
#[test]
fn outcomes_are_reproducible() {
    let m = &bsdf::shipped()[3];
    let a = test_bsdf(m.as_ref(), &small()).unwrap();
    let b = test_bsdf(m.as_ref(), &small()).unwrap();
    let stat = |o: &mcverify::check::bsdf::BsdfOutcome| -> Vec<Option<f64>> {
        o.incident
            .iter()
            .map(|i| i.chi2.as_ref().and_then(|c| c.statistic))
            .collect()
    };
    assert_eq!(stat(&a), stat(&b));
    let c = test_bsdf(m.as_ref(), &BsdfConfig { seed: 9, ..small() }).unwrap();
    assert_ne!(stat(&a), stat(&c));
}

/// Exact identities the models rest on: Fresnel's symmetry, the union of bands, the
/// dielectric's generalised reciprocity at a transmitted pair.
#[test]
fn model_identities() {
    let f = bsdf::fresnel_dielectric(0.6, 1.5);
    let sin_t = (1.0f64 - 0.36).sqrt() / 1.5;
    let cos_t = (1.0 - sin_t * sin_t).sqrt();
    assert!((f - bsdf::fresnel_dielectric(cos_t, 1.0 / 1.5)).abs() < 1e-14);
    assert_eq!(bsdf::fresnel_dielectric(0.1, 1.0 / 1.5), 1.0);
    let d = &bsdf::shipped()[6];
    let (wi, wo) = (direction_at(30.0), -direction_at(20.0));
    let (a, b) = (d.eval(wi, wo) * 1.0, d.eval(wo, wi) * 1.5 * 1.5);
    assert!(a > 0.0 && (a - b).abs() < 1e-12 * a, "{a} {b}");
}

/// The rough dielectric seen from inside, where total internal reflection bounds the
/// transmission lobe: its returned fraction and its mean weight at 2 x 10^6 draws per direction
/// (standard errors ~2e-4, a tenth of a 0.2 % bias), at seed 5 (family-wise 1 %).
#[test]
fn the_dielectric_from_inside_returns_what_its_pdf_claims() {
    let d = &bsdf::shipped()[6];
    let wis: Vec<DVec3> = [180.0, 135.0, 100.0].map(direction_at).to_vec();
    let out = test_bsdf_at(
        d.as_ref(),
        &wis,
        &BsdfConfig {
            samples: 100_000,
            checks: 2_000_000,
            seed: 5,
            ..BsdfConfig::default()
        },
    )
    .unwrap();
    for o in &out.incident {
        let f = o.furnace.as_ref();
        eprintln!(
            "theta_i = {}: pdf integral {:.6}, returned {:.6}, albedo {:.6}, mean weight {:.6} +- {:.1e}",
            o.theta_deg,
            o.pdf_integral.unwrap_or(f64::NAN),
            o.returned_fraction.unwrap_or(f64::NAN),
            f.map_or(f64::NAN, |f| f.cubature),
            f.map_or(f64::NAN, |f| f.mean_weight),
            f.map_or(f64::NAN, |f| f.standard_error)
        );
    }
    assert!(out.passed, "{}", out.reason);
}

/// The furnace's mean-weight interval holds its level on the weights a good model makes: nearly
/// all 1, and 0 with probability 1e-3 (a rare lost path). 2000 runs of 500 weights, seed fixed,
/// level alpha = 5 %: the empirical Bernstein bound rejects at most its level (a run beyond 130
/// rejections has probability below 1e-3 at a rate of 5 %; the bound is conservative, so the
/// count is far lower), while the normal-theory interval `z se` it replaced rejects every run
/// that met no lost path (probability 0.999^500 = 0.61).
#[test]
fn the_mean_weight_bound_holds_its_level_on_rare_losses() {
    use mcverify::check::bsdf::mean_weight_bound;
    use mcverify::rng::mix64;
    let (alpha, n, runs, p_lost) = (0.05, 500u64, 2000u64, 1e-3);
    let mu = 1.0 - p_lost;
    let z = 1.959_963_984_540_054;
    let (mut new_rejects, mut old_rejects) = (0, 0);
    for r in 0..runs {
        let (mut s, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let u = (mix64(mix64(r ^ 0x5eed) ^ i) >> 11) as f64 / (1u64 << 53) as f64;
            let w = if u < p_lost { 0.0 } else { 1.0 };
            s += w;
            s2 += w * w;
        }
        let nf = n as f64;
        let mean = s / nf;
        let var = ((s2 / nf - mean * mean) * nf / (nf - 1.0)).max(0.0);
        let se = (var / nf).sqrt();
        new_rejects += ((mean - mu).abs() > mean_weight_bound(se, n, 1.0, alpha)) as u32;
        old_rejects += ((mean - mu).abs() > z * se) as u32;
    }
    assert!(new_rejects <= 130, "{new_rejects} of {runs} rejected");
    // The reported p-value is the level at which the bound is exactly reached.
    for (se, n, range, a) in [
        (1e-5, 2000, 1.0, 1e-4),
        (3e-3, 10_000, 2.5, 0.01),
        (0.0, 50, 1.0, 0.3),
    ] {
        let b = mean_weight_bound(se, n, range, a);
        let p = mcverify::check::bsdf::mean_weight_p_value(b, se, n, range);
        assert!((p - a).abs() <= 1e-9 * a, "{p} vs {a}");
    }
    assert!(
        old_rejects > 1000,
        "{old_rejects} of {runs} rejected by z se"
    );
}
