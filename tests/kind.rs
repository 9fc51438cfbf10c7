//! The shape of an experiment kind, shown by the smallest one: a spec, a pure run, a writer and a
//! verdict are all a kind needs for the one runner (`study::execute`) to validate it, check its
//! output directory first, run it, write `result.json` and `run.json`, and give its verdict.

use mcverify::output::{Envelope, write_json};
use mcverify::study::{Env, Error, Executed, Kind, SpecError, Verdict, WriteOptions, execute};
use std::path::Path;

/// Estimates pi by the fraction of a fixed lattice inside the quarter disk (no randomness).
struct QuarterDisk;

#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Spec {
    side: u32,
}

#[derive(serde::Serialize)]
struct Estimate {
    pi: f64,
}

impl Kind for QuarterDisk {
    const NAME: &'static str = "quarter_disk";
    type Spec = Spec;
    type Result = Estimate;
    fn validate(spec: &Spec) -> Result<(), SpecError> {
        if spec.side == 0 || spec.side > 4096 {
            return Err(SpecError::field("side", spec.side, "in 1..=4096"));
        }
        Ok(())
    }
    fn run(spec: &Spec, env: &mut Env) -> Result<Estimate, Error> {
        (env.progress)("counting");
        let n = spec.side as f64;
        let inside = (0..spec.side)
            .flat_map(|i| (0..spec.side).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let (x, y) = ((i as f64 + 0.5) / n, (j as f64 + 0.5) / n);
                x * x + y * y < 1.0
            })
            .count();
        Ok(Estimate {
            pi: 4.0 * inside as f64 / (n * n),
        })
    }
    fn write(dir: &Path, spec: &Spec, r: &Estimate, _: WriteOptions) -> Result<(), Error> {
        let env = Envelope::new(Self::NAME, 0, spec, r);
        Ok(write_json(&dir.join("result.json"), &env)?)
    }
    fn verdict(_: &Spec, r: &Estimate) -> Verdict {
        let passed = (r.pi - std::f64::consts::PI).abs() < 1e-3;
        Verdict {
            passed,
            summary: format!("pi ~ {:.5}", r.pi),
        }
    }
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-kind-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_new_kind_runs_through_the_one_runner() {
    let out = scratch("ok");
    let mut lines = Vec::new();
    let Executed { result, verdict } = execute::<QuarterDisk>(
        &Spec { side: 1000 },
        &out,
        WriteOptions::default(),
        &mut |l| lines.push(l.to_string()),
    )
    .unwrap();
    assert!(verdict.passed, "{}", verdict.summary);
    assert!((result.pi - std::f64::consts::PI).abs() < 1e-3);
    assert_eq!(lines, ["counting"]);
    let json = std::fs::read_to_string(out.join("result.json")).unwrap();
    assert!(json.contains("\"kind\": \"quarter_disk\"") && json.contains("\"side\": 1000"));
    assert!(
        out.join("run.json").is_file(),
        "run.json holds the volatile facts"
    );
    // A coarse lattice misses the tolerance: the verdict fails, the run does not error.
    let v = execute::<QuarterDisk>(
        &Spec { side: 10 },
        &out,
        WriteOptions::default(),
        &mut |_| {},
    )
    .unwrap()
    .verdict;
    assert!(!v.passed, "{}", v.summary);
}

#[test]
fn the_runner_validates_and_checks_the_output_before_the_work() {
    let out = scratch("bad");
    let e = execute::<QuarterDisk>(
        &Spec { side: 0 },
        &out,
        WriteOptions::default(),
        &mut |_| {},
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("side") && e.contains("1..=4096"), "{e}");
    assert!(!out.exists(), "nothing is written for an invalid spec");
    // An output path under a regular file is refused before the run starts.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("file"), "x").unwrap();
    let mut ran = false;
    let e = execute::<QuarterDisk>(
        &Spec { side: 10 },
        &out.join("file/sub"),
        WriteOptions::default(),
        &mut |_| ran = true,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("is a file, not a directory"), "{e}");
    assert!(!ran, "the run did not start");
}
