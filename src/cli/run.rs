//! `mcverify run SPEC.toml` (one experiment) and `mcverify report` (the main job: every default
//! experiment, then `reports/index.html`).

use super::Status;
use mcverify::report;
use mcverify::study::{self, Experiment};
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

// Arguments of `mcverify run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The experiment spec (TOML with a `kind` field).
    spec: PathBuf,
    /// Output directory (default: `reports/<spec file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Which of the spec's `[scale.*]` overrides to apply.
    #[arg(long, default_value = "quick")]
    scale: study::Scale,
}

// Arguments of `mcverify report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Directory holding the experiment specs.
    #[arg(long, default_value = "experiments")]
    experiments: PathBuf,
    /// Root directory of the reports.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// Which of the specs' `[scale.*]` overrides to apply (quick: CI and the committed report).
    #[arg(long, default_value = "quick")]
    scale: study::Scale,
}

/// `Pass` when `passed`, else `GateFailed`.
fn gate(passed: bool) -> Status {
    if passed {
        Status::Pass
    } else {
        Status::GateFailed
    }
}

/// `PASS`, or `FAIL: ` and what failed.
fn verdict<S: AsRef<str>>(passed: bool, failures: &[S], sep: &str) -> String {
    if passed {
        "PASS".into()
    } else {
        let f: Vec<&str> = failures.iter().map(AsRef::as_ref).collect();
        format!("FAIL: {}", f.join(sep))
    }
}

/// Run one experiment into `out`; returns its status and a one-line summary.
pub fn run_experiment(exp: &Experiment, out: &Path) -> anyhow::Result<(Status, String)> {
    let started = SystemTime::now();
    let t0 = Instant::now();
    let mut timings = std::collections::BTreeMap::new();
    let (status, summary) = match exp {
        Experiment::Bench(spec) => super::bench::run_spec(spec, out)?,
        Experiment::Chi2(spec) => {
            let r = study::chi2::run(spec)?;
            report::chi2::write(out, spec, &r, true)?;
            let s = format!(
                "chi-square gate: {} cases ({} planted bugs) at N = {}: {}",
                r.cases.len(),
                r.cases.iter().filter(|c| c.planted).count(),
                spec.samples,
                verdict(r.passed, &r.failures, ", ")
            );
            (gate(r.passed), s)
        }
        Experiment::Chi2FalseAlarm(spec) => {
            let r = study::chi2::run_false_alarm(spec)?;
            report::chi2_studies::write_false_alarm(out, spec, &r)?;
            let s = format!(
                "chi-square false alarms: {} / {} = {:.4} at alpha = {}, 99% interval [{:.4}, {:.4}]: {}",
                r.rejections,
                r.tests,
                r.rate,
                r.alpha,
                r.interval_99[0],
                r.interval_99[1],
                if r.consistent {
                    "consistent"
                } else {
                    "INCONSISTENT"
                }
            );
            (gate(r.consistent), s)
        }
        Experiment::Chi2Power(spec) => {
            let r = study::chi2::run_power(spec)?;
            report::chi2_studies::write_power(out, spec, &r)?;
            let uncertain: Vec<&str> = r
                .cases
                .iter()
                .filter(|c| c.certain_at.is_none())
                .map(|c| c.name.as_str())
                .collect();
            let s = format!(
                "chi-square power: {} planted bugs; not certain within the ladder: {:?}",
                r.cases.len(),
                uncertain
            );
            (Status::Pass, s)
        }
        Experiment::Convergence(spec) => {
            let r = study::convergence::run(spec)?;
            report::convergence::write(out, spec, &r, true)?;
            let s = format!(
                "convergence: {} series, {}",
                r.series.len(),
                verdict(r.passed, &r.failures, "; ")
            );
            (gate(r.passed), s)
        }
        Experiment::Pointsets(spec) => {
            let r = study::pointsets::run(spec)?;
            study::pointsets::write_report(out, spec, &r)?;
            let failed: Vec<&str> = r
                .gates
                .iter()
                .filter(|g| !g.pass)
                .map(|g| g.name.as_str())
                .collect();
            let s = format!(
                "point sets: {} gates, {}",
                r.gates.len(),
                verdict(failed.is_empty(), &failed, ", ")
            );
            (gate(r.passed()), s)
        }
        Experiment::Render(spec) => super::render::run_study(spec, out, &mut timings)?,
        Experiment::Lecture(spec) => {
            let r = study::lecture::run(spec)?;
            report::lecture::write(out, spec, &r)?;
            let s = format!(
                "lecture figures: naive polar {:.3} inside r < 1/2 (uniform 0.25), rejection acceptance {:.4} (pi/4 = 0.7854), mean cos uniform {:.3} / cosine {:.3}: {}",
                r.disks[0].inner_fraction.measured,
                r.rejection.acceptance.measured,
                r.hemispheres[0].mean_cos[0],
                r.hemispheres[1].mean_cos[0],
                verdict(r.passed, &r.failures, "; ")
            );
            (gate(r.passed), s)
        }
    };
    let mut info = report::RunInfo::collect(started, t0.elapsed().as_secs_f64());
    info.timings.extend(timings);
    report::write_json(&out.join("run.json"), &info)?;
    Ok((status, summary))
}

fn default_out(spec: &Path, root: &Path) -> PathBuf {
    root.join(
        spec.file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "experiment".into()),
    )
}

/// `mcverify run`.
pub fn run(args: RunArgs) -> anyhow::Result<Status> {
    let exp = study::load_scaled(&args.spec, args.scale)?;
    exp.validate()
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.spec.display()))?;
    let out = args
        .out
        .unwrap_or_else(|| default_out(&args.spec, Path::new("reports")));
    let (status, summary) = run_experiment(&exp, &out)?;
    println!("{summary}");
    println!("wrote {}", out.display());
    Ok(status)
}

/// The order in which `mcverify report` runs and lists the experiments it finds (spec file names);
/// any other spec in the folder follows, alphabetically.
pub const REPORT_ORDER: &[&str] = &[
    "lecture.toml",
    "chi2.toml",
    "chi2-false-alarm.toml",
    "chi2-power.toml",
    "pointsets.toml",
    "convergence.toml",
    "convergence-lecture.toml",
    "render-cornell.toml",
    "render-small-light.toml",
    "render-ao-detail.toml",
    "bench.toml",
];

/// The spec files of `dir` in report order.
fn report_specs(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir)
        .map_err(|e| anyhow::anyhow!("cannot read experiments folder {}: {e}", dir.display()))?;
    let mut names: Vec<String> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    let rank = |n: &String| {
        REPORT_ORDER
            .iter()
            .position(|o| o == n)
            .unwrap_or(REPORT_ORDER.len())
    };
    names.sort_by(|a, b| rank(a).cmp(&rank(b)).then(a.cmp(b)));
    if names.is_empty() {
        anyhow::bail!("no experiment specs (*.toml) in {}", dir.display());
    }
    Ok(names.into_iter().map(|n| dir.join(n)).collect())
}

/// `mcverify report`.
pub fn report(args: ReportArgs) -> anyhow::Result<Status> {
    let specs = report_specs(&args.experiments)?;
    // Parse every spec first: a typo in the last one is reported before an hour of work.
    let exps = specs
        .iter()
        .map(|p| -> anyhow::Result<Experiment> {
            let exp = study::load_scaled(p, args.scale)?;
            exp.validate()
                .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            Ok(exp)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut status = Status::Pass;
    let mut rows = Vec::new();
    let t_all = Instant::now();
    for (k, (path, exp)) in specs.iter().zip(&exps).enumerate() {
        let out = default_out(path, &args.out);
        println!(
            "[{}/{}] {} ({} scale) ...",
            k + 1,
            specs.len(),
            path.display(),
            args.scale.name()
        );
        let t0 = Instant::now();
        let (s, summary) = run_experiment(exp, &out)?;
        let seconds = t0.elapsed().as_secs_f64();
        println!("      {summary} ({seconds:.1} s)");
        if s == Status::GateFailed {
            status = Status::GateFailed;
        }
        rows.push(report::index::Row {
            dir: out
                .strip_prefix(&args.out)
                .unwrap_or(&out)
                .display()
                .to_string(),
            spec: path.display().to_string(),
            kind: exp.kind().to_string(),
            passed: s == Status::Pass,
            summary,
            seconds,
        });
    }
    let index = args.out.join("index.html");
    report::index::write(&args.out, args.scale.name(), &rows)?;
    println!(
        "wrote {} ({} experiments in {:.1} s): {}",
        index.display(),
        rows.len(),
        t_all.elapsed().as_secs_f64(),
        if status == Status::Pass {
            "PASS"
        } else {
            "FAIL"
        }
    );
    Ok(status)
}
