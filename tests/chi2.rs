//! The chi-square harness end to end: the registered suite, planted bugs, exactness at large N,
//! false-alarm rate, and reproducibility across thread counts.

use mcverify::stats::chi2::{Config, sidak};
use mcverify::study::catalog;
use mcverify::study::chi2::{FalseAlarmSpec, Spec, alpha_per_test, run, run_false_alarm, select};

/// Every correct warp is accepted and every planted bug rejected at the default N (10^6), one seed,
/// family-wise false-alarm rate 1 % (Sidak over the run): so this test fails spuriously with
/// probability < 1 % per seed, and the seed is fixed.
#[test]
fn the_gate_passes_at_default_settings() {
    let r = run(&Spec {
        seed: 1,
        ..Spec::default()
    })
    .unwrap();
    let failures: Vec<String> = r
        .cases
        .iter()
        .filter(|c| !c.pass)
        .map(|c| format!("{}: {}", c.outcome.name, c.outcome.reason))
        .collect();
    assert!(r.passed && failures.is_empty(), "{failures:#?}");
    assert!(r.cases.iter().filter(|c| c.planted).count() >= 10);
    for c in r.cases.iter().filter(|c| !c.planted) {
        let i = c.outcome.pdf_integral.unwrap();
        assert!(
            (i - 1.0).abs() < 1e-9,
            "{}: pdf integral {i}",
            c.outcome.name
        );
        if let Some(e) = c.outcome.max_inverse_error {
            assert!(e < 1e-6, "{}: inverse error {e}", c.outcome.name);
        }
    }
}

/// Each planted bug is rejected at every one of 100 seeds at the default N, by the same code path
/// as the gate, at the gate's own per-test level. The subtle bugs are left to the power study
/// (`experiments/chi2-subtle-power.toml`), which tests them at 300 seeds (these 100 among them) at
/// the N the gate uses.
#[test]
fn planted_bugs_are_rejected_at_100_seeds() {
    let alpha = alpha_per_test(&Spec::default()).unwrap();
    let planted = catalog::planted_cases();
    let mut misses = Vec::new();
    for case in planted.iter().filter(|c| c.gate_samples.is_none()) {
        for seed in 0..100 {
            let cfg = Config {
                seed,
                alpha,
                keep_points: 0,
                ..Config::default()
            };
            let o = case.run(&cfg).unwrap();
            if o.accepted {
                misses.push(format!(
                    "{} accepted at seed {seed}: {}",
                    case.name, o.reason
                ));
            }
        }
    }
    assert!(misses.is_empty(), "{misses:#?}");
}

/// The gate tests a subtle planted bug with at least its gate N, whatever `samples` says (below
/// it the bug's power is not known), and the other cases with `samples`.
#[test]
fn the_gate_tests_a_subtle_bug_at_its_gate_n() {
    let id = "planted_spherical_triangle_skew";
    let gate_n = mcverify::warp::planted::gate_samples(id).unwrap();
    let r = run(&Spec {
        samples: 1000,
        warps: vec![id.into(), "tent_1d".into()],
        ..Spec::default()
    })
    .unwrap();
    let by_id = |i: &str| r.cases.iter().find(|c| c.id == i).unwrap();
    assert_eq!(by_id(id).outcome.samples, gate_n);
    assert_eq!(by_id("tent_1d").outcome.samples, 1000);
    assert!(!by_id(id).outcome.accepted, "{}", by_id(id).outcome.reason);
    assert!(mcverify::warp::planted::gate_samples("tent_1d").is_none());
}

/// Each planted bug is rejected for the reason its defect implies, by the check that should see
/// it (not only `accepted == false`): a wrong density of a one-to-one map with an inverse by the
/// pointwise Jacobian check, a density that integrates to the wrong total by the integral check,
/// a shape error of a map without an inverse by the statistic, and the invalid samples, negative
/// densities and broken inverses by their pre-checks. Deterministic checks at fixed seeds 0..4
/// (the statistic's rejections are at p = 0 to machine precision), so no false-alarm rate.
#[test]
fn every_planted_bug_is_rejected_for_its_own_reason() {
    const JACOBIAN: &str = "|det DT(u)| =";
    const INTEGRAL: &str = "integrates to";
    const STATISTIC: &str = "the samples do not follow the claimed pdf";
    let expected: &[(&str, &str)] = &[
        ("planted_naive_disk_claimed_uniform", JACOBIAN),
        ("planted_distribution2d_wrong_marginal", JACOBIAN),
        ("planted_bilinear_transposed_weights", JACOBIAN),
        ("planted_cosine_claimed_uniform", JACOBIAN),
        ("planted_spherical_triangle_with_area_pdf", JACOBIAN),
        ("planted_ggx_alpha_1pct", JACOBIAN),
        ("planted_vmf_kappa_2pct", JACOBIAN),
        ("planted_envmap_table_missing_sin", JACOBIAN),
        ("planted_envmap_half_texel_offset", JACOBIAN),
        ("planted_envmap_flipped_v", JACOBIAN),
        ("planted_pdf_times_two", INTEGRAL),
        ("planted_beckmann_missing_cos", INTEGRAL),
        ("planted_light_missing_conversion", INTEGRAL),
        ("planted_pdf_below_horizon", INTEGRAL),
        ("planted_exponential_untruncated_pdf", INTEGRAL),
        ("planted_envmap_pdf_missing_sin", INTEGRAL),
        ("planted_triangle_missing_sqrt", STATISTIC),
        ("planted_hemisphere_missing_sin", STATISTIC),
        ("planted_cone_area_density", STATISTIC),
        ("planted_disk_nan_at_center", "is not finite"),
        ("planted_negative_pdf", "the pdf is -"),
        ("planted_unnormalised_direction", "is not a unit vector"),
        (
            "planted_cosine_wrong_inverse",
            "the inverse misses its round trip",
        ),
        // The subtle bugs: the claimed density is the correct one and there is no inverse, so
        // only the statistic sees them (at the N the gate tests them with).
        ("planted_concentric_octant_skew", STATISTIC),
        ("planted_cosine_azimuthal_wobble", STATISTIC),
        ("planted_cone_sampled_narrower", STATISTIC),
        ("planted_spherical_triangle_skew", STATISTIC),
        ("planted_narrow_cone_radial_skew", STATISTIC),
        ("planted_ggx_alpha_0p8pct_no_inverse", STATISTIC),
        ("planted_ggx_tail_mirror_shift", STATISTIC),
        ("planted_exponential_rate_2pct", STATISTIC),
    ];
    let alpha = alpha_per_test(&Spec::default()).unwrap();
    let planted = catalog::planted_cases();
    assert_eq!(
        planted.len(),
        expected.len(),
        "every planted bug has an expected reason"
    );
    let mut wrong = Vec::new();
    for case in &planted {
        let (_, why) = expected
            .iter()
            .find(|(id, _)| *id == case.id)
            .unwrap_or_else(|| panic!("{}: no expected reason in this table", case.id));
        for seed in 0..4 {
            let cfg = Config {
                seed,
                alpha,
                keep_points: 0,
                samples: Config::default()
                    .samples
                    .max(case.gate_samples.unwrap_or(0)),
                ..Config::default()
            };
            let o = case.run(&cfg).unwrap();
            if o.accepted || !o.reason.contains(why) {
                wrong.push(format!(
                    "{} at seed {seed}: expected '{why}', got: {}",
                    case.id, o.reason
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// Correct warps with discontinuous densities are not rejected at 10^8 samples: the cell integrals
/// are exact where a support boundary cuts a cell. Level 1 % family-wise over these cases.
#[test]
fn exact_integration_holds_at_1e8_samples() {
    let patterns: Vec<String> = [
        "uniform_triangle",
        "uniform_cone(cos_max=0.5)",
        "uniform_disk_concentric",
        "uniform_disk_polar",
        "naive_disk_polar",
        "uniform_hemisphere",
        "piecewise_constant_2d(16x8)",
        "light_triangle_area",
        "spherical_triangle",
        "tent",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let cases = select(&patterns, false).unwrap();
    let alpha = sidak(0.01, cases.len());
    let mut bad = Vec::new();
    for c in &cases {
        let o = c
            .run(&Config {
                samples: 100_000_000,
                seed: 11,
                alpha,
                keep_points: 0,
                ..Config::default()
            })
            .unwrap();
        if !o.accepted {
            bad.push(format!("{}: {}", o.name, o.reason));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Over 200 seeds the rejection rate of correct warps at alpha = 0.01 is not above 0.01: the
/// 99 % Clopper-Pearson interval's lower end is at most 0.01 (one-sided, since the two
/// resolutions' Bonferroni p-value is conservative), and the fine and the coarse p-values are
/// each uniform (KS distance below its 1 % critical value). Each check has a false-alarm rate of
/// at most about 1 %, and the seeds are fixed.
#[test]
fn false_alarm_rate_matches_alpha() {
    let spec = FalseAlarmSpec {
        samples: 100_000,
        seed: 1000,
        seeds: 200,
        alpha: 0.01,
        warps: [
            "uniform_disk_concentric",
            "uniform_triangle",
            "cosine_hemisphere",
            "uniform_cone",
            "ggx(alpha=0.5)",
            "light_triangle_area",
            "piecewise_constant_2d(16x8)",
            "tent_1d",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
    };
    let r = run_false_alarm(&spec).unwrap();
    assert!(r.tests >= 200 * 8);
    assert!(
        r.consistent,
        "rate {} ({} / {}), 99% interval {:?}",
        r.rate, r.rejections, r.tests, r.interval_99
    );
    assert!(
        r.ks_distance < r.ks_critical_99,
        "KS {} >= {}",
        r.ks_distance,
        r.ks_critical_99
    );
    // The gate's cells test two resolutions: the rate is checked one-sided (Bonferroni is
    // conservative), and the coarse p-values must be uniform as well as the fine ones.
    assert!(r.one_sided);
    let coarse = r.coarse_ks_distance.expect("two resolutions");
    assert!(
        coarse < r.ks_critical_99,
        "coarse KS {coarse} >= {}",
        r.ks_critical_99
    );
    for c in &r.cases {
        assert!(
            c.other_failures.is_empty(),
            "{}: {:?}",
            c.name,
            c.other_failures
        );
    }
}

/// The same spec and seed give byte-identical JSON with 1 and with 3 worker threads.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let spec = Spec {
        samples: 300_000,
        seed: 5,
        warps: vec!["*disk*".into(), "ggx*".into(), "planted_cone*".into()],
        ..Spec::default()
    };
    let json = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| serde_json::to_string(&run(&spec).unwrap()).unwrap())
    };
    let (a, b) = (json(1), json(3));
    assert!(a == b, "results differ between 1 and 3 threads");
}

/// The spec of the false-alarm records below (every correct warp, 40 seeds) and its cases.
fn records_spec() -> (FalseAlarmSpec, Vec<catalog::Case>) {
    let spec = FalseAlarmSpec {
        samples: 1000,
        seed: 0,
        seeds: 40,
        alpha: 0.01,
        warps: vec!["*".into()],
    };
    let cases = select(&spec.warps, false).unwrap();
    (spec, cases)
}

/// One warp with an inflated false-alarm rate cannot hide in the pool: 45 warps x 40 seeds of
/// test records where every warp but one rejects once at most, with uniform p-values, and one
/// warp rejects 8 of its 40 (20x the level; p-values piled near 0). The pooled rate (16 / 1800,
/// the committed quick study's) stays consistent with alpha, so the pooled check alone (the
/// study's verdict before) passes; the per-warp binomial and Anderson-Darling checks flag that
/// warp, name it and say why, and the verdict fails.
#[test]
fn one_inflated_warp_is_flagged_by_the_per_warp_checks() {
    use mcverify::study::chi2::false_alarm::{FalseAlarmTest, assemble};
    let (spec, cases) = records_spec();
    let bad = 7;
    let mut tests = Vec::new();
    let mut extra = 16 - 8;
    for c in 0..cases.len() {
        for s in 0..40u32 {
            let p = if c == bad {
                if s < 8 {
                    0.001 * (s + 1) as f64 / 8.0
                } else {
                    (s as f64 - 7.5) / 32.5
                }
            } else if s == 0 && extra > 0 {
                extra -= 1;
                0.005
            } else {
                (s as f64 + 0.5 + c as f64 * 0.01) / 40.0
            };
            tests.push(FalseAlarmTest {
                p_value: Some(p),
                resolutions: None,
                rejected: p < 0.01,
                reason: (p < 0.01).then(|| "p-value below alpha".into()),
            });
        }
    }
    let r = assemble(&spec, tests).unwrap();
    assert_eq!(r.rejections, 16);
    assert!(r.consistent, "{:?}", r.interval_99);
    let name = &cases[bad].name;
    assert!(
        r.flagged
            .iter()
            .any(|f| f.starts_with(name.as_str()) && f.contains("inflated")),
        "{:#?}",
        r.flagged
    );
    assert!(
        r.flagged
            .iter()
            .any(|f| f.starts_with(name.as_str()) && f.contains("Anderson-Darling")),
        "{:#?}",
        r.flagged
    );
    assert!(
        r.flagged.iter().all(|f| f.starts_with(name.as_str())),
        "{:#?}",
        r.flagged
    );
    assert_eq!(r.flagged_from, 5);
}

/// Under two resolutions (the gate's cells) a warp whose coarse p-values pile near 0 while its
/// fine ones are uniform is flagged by the coarse Anderson-Darling check alone, and the
/// conservative Bonferroni rate (well below alpha) counts as not above alpha: 45 warps x 40 seeds
/// of test records, the bad warp's coarse p-values `((s + 0.5) / 40)^3`, no test rejected.
#[test]
fn a_warp_with_skewed_coarse_p_values_is_flagged_under_two_resolutions() {
    use mcverify::study::chi2::false_alarm::{FalseAlarmTest, assemble};
    let (spec, cases) = records_spec();
    let bad = 3;
    let mut tests = Vec::new();
    for c in 0..cases.len() {
        for s in 0..40u32 {
            let u = (s as f64 + 0.5) / 40.0;
            let fine = (u + c as f64 * 0.001).min(1.0);
            let coarse = if c == bad {
                u.powi(3).max(0.011)
            } else {
                1.0 - u
            };
            tests.push(FalseAlarmTest {
                p_value: Some((2.0 * fine.min(coarse)).min(1.0)),
                resolutions: Some([fine, coarse]),
                rejected: false,
                reason: None,
            });
        }
    }
    let r = assemble(&spec, tests).unwrap();
    assert!(r.one_sided && r.consistent, "{:?}", r.interval_99);
    assert!(r.coarse_ks_distance.is_some());
    let name = &cases[bad].name;
    assert_eq!(r.flagged.len(), 1, "{:#?}", r.flagged);
    assert!(
        r.flagged[0].starts_with(name.as_str()) && r.flagged[0].contains("coarse resolution"),
        "{:#?}",
        r.flagged
    );
}
