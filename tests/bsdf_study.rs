//! The BSDF gate (`kind = "bsdf"`) and the BSDFs in the chi-square gate: the spec names its bad
//! fields; a small run passes with every planted bug rejected for its expected check; the
//! verdict fails when a planted bug is accepted or rejected by another check; the writer makes
//! its files; the chi-square gate splits its family-wise rate over warps and BSDFs.
//!
//! False alarms: the runs that must PASS test correct models at family-wise 1 % (Sidak over the
//! run's statistical tests), at fixed seeds and sizes chosen before the first run.

use mcverify::bsdf::{Lambertian, planted::planted};
use mcverify::stats::chi2::sidak;
use mcverify::study::bsdf::{self, BsdfGate, Detection, Model, Plan, Spec, run_plan};
use mcverify::study::{self, SpecError, WriteOptions};

/// Small sizes: every model, dielectrics from above on 24 x 12 cells (the quick spec's grid).
fn small(seed: u64) -> Spec {
    Spec {
        samples: 10_000,
        checks: 2_000,
        transmission_resolution: Some([24, 12]),
        from_below: false,
        seed,
        ..Spec::default()
    }
}

fn field_of(e: SpecError) -> String {
    match e {
        SpecError::Field { field, .. } => field.to_string(),
        e => panic!("not a field error: {e}"),
    }
}

#[test]
fn the_spec_names_its_bad_fields() {
    let bad = |f: &dyn Fn(&mut Spec)| {
        let mut s = Spec::default();
        f(&mut s);
        field_of(s.validate().unwrap_err())
    };
    assert_eq!(bad(&|s| s.samples = 0), "samples");
    assert_eq!(bad(&|s| s.checks = 1), "checks");
    assert_eq!(
        bad(&|s| s.transmission_samples = Some(0)),
        "transmission_samples"
    );
    assert_eq!(bad(&|s| s.family_alpha = 1.0), "family_alpha");
    assert_eq!(bad(&|s| s.family_alpha = f64::NAN), "family_alpha");
    assert_eq!(bad(&|s| s.models = vec![]), "models");
    assert_eq!(
        bad(&|s| s.transmission_resolution = Some([0, 5])),
        "transmission_resolution"
    );
    let ladder = |l: Vec<u64>, seeds| {
        move |s: &mut Spec| {
            s.detection = Some(Detection {
                ladder: l.clone(),
                seeds,
            })
        }
    };
    assert_eq!(bad(&ladder(vec![1000, 100], 10)), "detection.ladder");
    assert_eq!(bad(&ladder(vec![], 10)), "detection.ladder");
    assert_eq!(bad(&ladder(vec![1000], 0)), "detection.seeds");
    // A pattern matching no model is named, with the known ids.
    let s = Spec {
        models: vec!["nothing*".into()],
        ..Spec::default()
    };
    let e = bsdf::run(&s).unwrap_err().to_string();
    assert!(e.contains("models") && e.contains("rough_conductor"), "{e}");
    // Unknown fields in a spec file are named.
    let e = study::parse("b.toml", "kind = \"bsdf\"\nsampels = 5\n").unwrap_err();
    assert!(e.to_string().contains("sampels"), "{e}");
    // The committed spec parses at both scales.
    for scale in [study::Scale::Quick, study::Scale::Full] {
        let exp = study::load_scaled("experiments/bsdf.toml".as_ref(), scale).unwrap();
        exp.validate().unwrap();
    }
}

/// Every shipped model accepted and every planted bug rejected by its expected check, at seed
/// 1 (family-wise false-alarm rate 1 %); the per-test level is Sidak over the correct models'
/// 3 tests per direction. (Before the furnace used the empirical Bernstein bound, the correct
/// Beckmann dielectric failed here at normal incidence: the mean of 2000 weights, 0.999987 with
/// standard error 8.2e-6, had met none of the rare lossy paths that bring the albedo to 0.999854.)
#[test]
fn a_small_run_passes_and_rejects_each_planted_bug_for_its_check() {
    let r = bsdf::run(&small(1)).unwrap();
    assert!(r.passed, "{:#?}", bsdf::failure_lines(&r));
    let dirs: usize = r
        .models
        .iter()
        .filter(|m| !m.planted)
        .map(|m| m.incident.len())
        .sum();
    assert_eq!(r.tests, 3 * dirs);
    assert_eq!(r.alpha_per_test, sidak(0.01, r.tests));
    let expected: Vec<(String, &str)> = planted()
        .into_iter()
        .map(|p| (p.bsdf.name(), p.check))
        .collect();
    assert_eq!(
        r.models.iter().filter(|m| m.planted).count(),
        expected.len()
    );
    for (name, check) in &expected {
        let m = r.models.iter().find(|m| &m.name == name).unwrap();
        assert!(
            !m.accepted && m.check.as_deref() == Some(*check),
            "{name}: {}",
            m.reason
        );
        assert!(m.reason.starts_with(check), "{}", m.reason);
    }
    for m in r.models.iter().filter(|m| !m.planted) {
        assert!(m.accepted && m.pass, "{}: {}", m.name, m.reason);
        for o in &m.incident {
            for p in [o.p_fraction, o.p_chi2, o.p_furnace] {
                assert!(
                    p.is_some_and(|p| p >= r.alpha_per_test),
                    "{}: {p:?}",
                    m.name
                );
            }
        }
    }
}

/// The verdict fails when a planted bug is accepted (a correct Lambertian under a planted name,
/// expecting `weight`) or rejected by a check other than its expected one.
#[test]
fn the_verdict_fails_when_a_planted_bug_is_missed_or_misattributed() {
    let spec = Spec {
        models: vec!["planted_weight*".into()],
        ..small(2)
    };
    let mut models = bsdf::matching(&spec.models, true);
    assert_eq!(models.len(), 1);
    // The weight bug, but expected by the wrong check.
    models[0].expected = Some("furnace".into());
    models.push(Model {
        bsdf: Box::new(Lambertian { albedo: 0.7 }),
        planted: true,
        defect: Some("none: a correct model posing as a planted bug".into()),
        expected: Some("weight".into()),
    });
    let plan = Plan::new(&spec, models, sidak(0.01, 3));
    let r = run_plan(&plan, &spec).unwrap();
    assert!(!r.passed);
    assert_eq!(r.failures.len(), 2, "{:?}", r.failures);
    let lines = bsdf::failure_lines(&r);
    assert!(lines[0].contains("expected `furnace`") && lines[0].contains("rejected by `weight`"));
    assert!(lines[1].contains("lambertian") && lines[1].contains("was accepted"));
    let v = <BsdfGate as study::Kind>::verdict(&spec, &r);
    assert!(!v.passed && v.summary.contains("FAIL"), "{}", v.summary);
}

/// The writer makes result.json, summary.md (with the consistency table), a heat map per
/// chi-square test and a furnace plot per model with furnace data; the detection study's
/// table is in the summary.
#[test]
fn the_writer_makes_its_files() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bsdf_study_writer");
    let _ = std::fs::remove_dir_all(&dir);
    let spec = Spec {
        models: vec!["lambertian*".into(), "planted_energy*".into()],
        detection: Some(Detection {
            ladder: vec![100, 1000],
            seeds: 2,
        }),
        ..small(3)
    };
    let done =
        study::execute::<BsdfGate>(&spec, &dir, WriteOptions::default(), &mut |_| {}).unwrap();
    assert!(done.verdict.passed, "{}", done.verdict.summary);
    let det = done.result.detection.as_ref().unwrap();
    assert_eq!(det.len(), 1);
    assert_eq!(det[0].rungs.len(), 2);
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(
        md.contains("## Consistency table") && md.contains("## Detection N"),
        "{md}"
    );
    let json = std::fs::read_to_string(dir.join("result.json")).unwrap();
    assert!(json.contains("\"p_chi2\"") && json.contains("\"albedo\""));
    let count = |sub: &str| std::fs::read_dir(dir.join(sub)).unwrap().count();
    // Two Lambertians at 3 directions each; the energy-gain bug fails its furnace check after
    // its chi-square test ran, so it has heat maps too.
    assert_eq!(count("plots"), 9);
    assert_eq!(count("furnace"), 3);
}

/// The chi-square gate includes the BSDFs its patterns match, with its family-wise rate split
/// over the warp tests and the BSDF tests; patterns naming only BSDFs are a valid gate.
#[test]
fn the_chi2_gate_includes_the_bsdfs() {
    use mcverify::study::chi2;
    let spec = chi2::Spec {
        samples: 100_000,
        seed: 4,
        warps: vec![
            "cosine_hemisphere".into(),
            "lambertian*".into(),
            "planted_unreachable*".into(),
        ],
        ..chi2::Spec::default()
    };
    let r = chi2::run(&spec).unwrap();
    let b = r.bsdf.as_ref().unwrap();
    assert_eq!(b.models.len(), 3);
    assert_eq!(r.tests, 1 + 2 * 3 * 3);
    assert_eq!(r.alpha_per_test, sidak(0.01, r.tests));
    assert_eq!(b.alpha_per_test, r.alpha_per_test);
    assert!(r.passed, "{:?}", r.failures);
    let only = chi2::run(&chi2::Spec {
        warps: vec!["lambertian(albedo=1)".into()],
        ..spec.clone()
    })
    .unwrap();
    assert!(only.cases.is_empty() && only.bsdf.as_ref().unwrap().models.len() == 1);
    // Patterns matching neither a warp nor a BSDF are an error naming `warps`.
    let e = chi2::run(&chi2::Spec {
        warps: vec!["nothing_at_all".into()],
        ..spec
    })
    .unwrap_err();
    assert!(e.to_string().contains("warps"), "{e}");
}
