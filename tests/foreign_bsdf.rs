//! The BSDF adapter for batch callbacks (`check::foreign_bsdf`) against the Rust adapter: every
//! shipped and every planted model, wrapped as a `ForeignBsdf` whose callbacks call the Rust
//! model, gets the outcome `test_bsdf` gives it (the serialised outcomes compared, wall times
//! left out) at two batch sizes; bad values reach the same checks; a failing callback is the
//! reason. Sizes were fixed before the first run and are small (the outcomes are compared, not
//! judged: no false-alarm rate is involved).

use glam::{DVec2, DVec3};
use mcverify::bsdf::{self, Bsdf, BsdfSample, Lambertian, Lobes, planted::planted};
use mcverify::check::bsdf::{BsdfConfig, Check, direction_at, incident_sweep, test_bsdf_at};
use mcverify::check::foreign_bsdf::{ForeignBsdf, test_foreign_bsdf_at};
use mcverify::stats::chi2::BatchResult;
use mcverify::support::Support;

fn cfg() -> BsdfConfig {
    BsdfConfig {
        samples: 20_000,
        checks: 4_000,
        seed: 5,
        resolution: Some([32, 16]),
        grid: [32, 16],
        ..BsdfConfig::default()
    }
}

fn dir(r: &[f64]) -> DVec3 {
    DVec3::new(r[0], r[1], r[2])
}

/// Test `m` through batch callbacks that call it, at `wis`, `batch` rows per call.
fn through_callbacks(
    m: &dyn Bsdf,
    wis: &[DVec3],
    batch: usize,
    cfg: &BsdfConfig,
) -> mcverify::check::bsdf::BsdfOutcome {
    let sample = |rows: &[f64], out: &mut [f64], valid: &mut [bool]| -> BatchResult {
        for ((r, o), v) in rows.chunks(6).zip(out.chunks_mut(5)).zip(valid.iter_mut()) {
            assert!(r.len() == 6 && o.len() == 5);
            match m.sample(dir(r), r[3], DVec2::new(r[4], r[5])) {
                Some(s) => {
                    o.copy_from_slice(&[s.wo.x, s.wo.y, s.wo.z, s.pdf, s.weight]);
                    *v = true;
                }
                None => *v = false,
            }
        }
        Ok(())
    };
    let eval = |rows: &[f64], out: &mut [f64]| -> BatchResult {
        for (r, o) in rows.chunks(6).zip(out.iter_mut()) {
            *o = m.eval(dir(r), dir(&r[3..]));
        }
        Ok(())
    };
    let pdf = |rows: &[f64], out: &mut [f64]| -> BatchResult {
        for (r, o) in rows.chunks(6).zip(out.iter_mut()) {
            *o = m.pdf(dir(r), dir(&r[3..]));
        }
        Ok(())
    };
    let ior = |w: DVec3| m.ior(w);
    let support = |wi: DVec3| -> Support { m.support(wi) };
    let f = ForeignBsdf {
        name: m.name(),
        lobes: m.lobes(),
        reciprocal: m.reciprocal(),
        lossless: m.lossless(),
        ior: Some(&ior),
        support: Some(&support),
        batch,
        sample: &sample,
        eval: &eval,
        pdf: &pdf,
    };
    test_foreign_bsdf_at(&f, wis, cfg).unwrap()
}

/// The outcome as JSON without the wall times.
fn json(o: &mcverify::check::bsdf::BsdfOutcome) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.remove("seconds");
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v = serde_json::to_value(o).unwrap();
    strip(&mut v);
    v
}

/// The directions each model is compared at: the Lambertians' default sweep, one oblique
/// direction for the others (from below for the dielectrics). The replay evaluates the cell
/// integrals once per refinement level, so these are the slow part.
fn wis_for(m: &dyn Bsdf) -> Vec<DVec3> {
    if m.lobes().transmission {
        vec![direction_at(135.0)]
    } else if m.name().starts_with("lambertian") {
        incident_sweep(m.lobes())
    } else {
        vec![direction_at(45.0)]
    }
}

fn same(m: &dyn Bsdf, wis: &[DVec3]) {
    let cfg = cfg();
    let direct = test_bsdf_at(m, wis, &cfg).unwrap();
    for batch in [777, 1 << 16] {
        let t = std::time::Instant::now();
        let foreign = through_callbacks(m, wis, batch, &cfg);
        eprintln!(
            "{} (batch {batch}, {:.2} s): {}",
            m.name(),
            t.elapsed().as_secs_f64(),
            foreign.reason
        );
        assert_eq!(
            json(&foreign),
            json(&direct),
            "{} at batch {batch}",
            m.name()
        );
    }
}

/// Whether a model's replay takes minutes: the dielectrics and the mixture refine their cell
/// integrals (pdf, then albedo) over many levels, and every level is a whole rerun.
fn slow(m: &dyn Bsdf) -> bool {
    m.lobes().transmission || m.name().starts_with("mixture")
}

/// Every shipped model but the slow ones: the same outcome (they pass here, and every field
/// matches).
#[test]
fn shipped_models_give_the_rust_outcome() {
    for m in bsdf::shipped().iter().filter(|m| !slow(m.as_ref())) {
        same(m.as_ref(), &wis_for(m.as_ref()));
    }
}

/// The slow shipped models (minutes each on 2 cores): `cargo test --release --test foreign_bsdf
/// -- --ignored`.
#[test]
#[ignore]
fn slow_shipped_models_give_the_rust_outcome() {
    for m in bsdf::shipped().iter().filter(|m| slow(m.as_ref())) {
        same(m.as_ref(), &wis_for(m.as_ref()));
    }
}

/// Every planted bug: the same outcome, so the same rejection and reason.
#[test]
fn planted_bugs_give_the_rust_outcome() {
    for p in planted() {
        let wis = wis_for(p.bsdf.as_ref());
        let direct = test_bsdf_at(p.bsdf.as_ref(), &wis, &cfg()).unwrap();
        assert!(!direct.passed, "{}", p.defect);
        same(p.bsdf.as_ref(), &wis);
    }
}

/// A model with bad values (a NaN direction, a pdf of 0 for a returned sample, an infinite
/// weight, a NaN pdf) and bad incident directions: the same checks and reasons as in Rust.
#[test]
fn bad_values_get_the_rust_reasons() {
    struct Bad(u8);
    impl Bsdf for Bad {
        fn name(&self) -> String {
            format!("bad {}", self.0)
        }
        fn sample(&self, wi: DVec3, a: f64, u: DVec2) -> Option<BsdfSample> {
            let mut s = Lambertian { albedo: 0.5 }.sample(wi, a, u)?;
            match self.0 {
                0 if u.x < 0.5 => s.wo = DVec3::NAN,
                1 => s.pdf = 0.0,
                2 => s.weight = f64::INFINITY,
                _ => {}
            }
            Some(s)
        }
        fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
            Lambertian { albedo: 0.5 }.eval(wi, wo)
        }
        fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
            if self.0 == 3 && wo.x > 0.5 {
                return f64::NAN;
            }
            Lambertian { albedo: 0.5 }.pdf(wi, wo)
        }
        fn lobes(&self) -> Lobes {
            Lobes::REFLECTION
        }
        fn reciprocal(&self) -> bool {
            true
        }
        fn lossless(&self) -> bool {
            false
        }
    }
    let wis = [DVec3::Z, DVec3::NAN, DVec3::X, -DVec3::Z];
    for (k, check) in [Check::Sample, Check::Sample, Check::Sample, Check::Values]
        .into_iter()
        .enumerate()
    {
        let m = Bad(k as u8);
        let direct = test_bsdf_at(&m, &wis, &cfg()).unwrap();
        assert_eq!(direct.check, Some(check), "{}", direct.reason);
        assert_eq!(direct.incident[1].check, Some(Check::Input));
        assert_eq!(
            json(&through_callbacks(&m, &wis, 1000, &cfg())),
            json(&direct)
        );
    }
}

/// A callback that fails ends the test at the first direction with the callback's name and
/// its words, whichever callback it is; settings beyond the limits are errors naming them.
#[test]
fn a_failing_callback_is_the_reason() {
    let l = Lambertian { albedo: 1.0 };
    let good_sample = |rows: &[f64], out: &mut [f64], valid: &mut [bool]| -> BatchResult {
        for ((r, o), v) in rows.chunks(6).zip(out.chunks_mut(5)).zip(valid.iter_mut()) {
            let s = l.sample(dir(r), r[3], DVec2::new(r[4], r[5])).unwrap();
            o.copy_from_slice(&[s.wo.x, s.wo.y, s.wo.z, s.pdf, s.weight]);
            *v = true;
        }
        Ok(())
    };
    let good_pdf = |rows: &[f64], out: &mut [f64]| -> BatchResult {
        for (r, o) in rows.chunks(6).zip(out.iter_mut()) {
            *o = l.pdf(dir(r), dir(&r[3..]));
        }
        Ok(())
    };
    let good_eval = |rows: &[f64], out: &mut [f64]| -> BatchResult {
        for (r, o) in rows.chunks(6).zip(out.iter_mut()) {
            *o = l.eval(dir(r), dir(&r[3..]));
        }
        Ok(())
    };
    let bad_sample =
        |_: &[f64], _: &mut [f64], _: &mut [bool]| -> BatchResult { Err("boom in sample".into()) };
    let bad_pair = |_: &[f64], _: &mut [f64]| -> BatchResult { Err("boom".into()) };
    let base = ForeignBsdf {
        name: "lambertian via callbacks".into(),
        lobes: Lobes::REFLECTION,
        reciprocal: true,
        lossless: true,
        ior: None,
        support: None,
        batch: 4096,
        sample: &good_sample,
        eval: &good_eval,
        pdf: &good_pdf,
    };
    let wis = [DVec3::Z];
    let ok = test_foreign_bsdf_at(&base, &wis, &cfg()).unwrap();
    assert!(ok.passed, "{}", ok.reason);
    for (f, words) in [
        (
            ForeignBsdf {
                sample: &bad_sample,
                name: base.name.clone(),
                ..base
            },
            "callback: the sample callback failed: boom in sample",
        ),
        (
            ForeignBsdf {
                pdf: &bad_pair,
                name: base.name.clone(),
                ..base
            },
            "callback: the pdf callback failed: boom",
        ),
        (
            ForeignBsdf {
                eval: &bad_pair,
                name: base.name.clone(),
                ..base
            },
            "callback: the eval callback failed: boom",
        ),
    ] {
        let out = test_foreign_bsdf_at(&f, &wis, &cfg()).unwrap();
        assert!(!out.passed);
        assert_eq!(out.check, Some(Check::Callback));
        assert!(out.reason.starts_with(words), "{}", out.reason);
    }
    let err = test_foreign_bsdf_at(
        &base,
        &wis,
        &BsdfConfig {
            samples: 1 << 40,
            ..cfg()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("samples = "), "{err}");
}
