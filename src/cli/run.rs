//! `mcverify run SPEC.toml` (one experiment) and `mcverify report` (the main job: every default
//! experiment, then `reports/index.html`).

use super::Status;
use mcverify::report;
use mcverify::study::{self, Experiment};
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

/// Arguments of `mcverify run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The experiment spec (TOML with a `kind` field).
    spec: PathBuf,
    /// Output directory (default: `reports/<spec file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Arguments of `mcverify report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Directory holding the experiment specs.
    #[arg(long, default_value = "experiments")]
    experiments: PathBuf,
    /// Root directory of the reports.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
}

/// Run one experiment into `out`; returns its status and a one-line summary.
pub fn run_experiment(exp: &Experiment, out: &Path) -> anyhow::Result<(Status, String)> {
    let started = SystemTime::now();
    let t0 = Instant::now();
    let mut timings = std::collections::BTreeMap::new();
    let (status, summary) = match exp {
        Experiment::Chi2(spec) => {
            let r = study::chi2::run(spec)?;
            report::chi2::write(out, spec, &r, true)?;
            let s = format!(
                "chi-square gate: {} cases ({} planted bugs) at N = {}: {}",
                r.cases.len(),
                r.cases.iter().filter(|c| c.planted).count(),
                spec.samples,
                if r.passed {
                    "PASS".to_string()
                } else {
                    format!("FAIL: {}", r.failures.join(", "))
                }
            );
            (
                if r.passed {
                    Status::Pass
                } else {
                    Status::GateFailed
                },
                s,
            )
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
            (
                if r.consistent {
                    Status::Pass
                } else {
                    Status::GateFailed
                },
                s,
            )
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
                if r.passed {
                    "PASS".to_string()
                } else {
                    format!("FAIL: {}", r.failures.join("; "))
                }
            );
            (
                if r.passed {
                    Status::Pass
                } else {
                    Status::GateFailed
                },
                s,
            )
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
                if failed.is_empty() {
                    "PASS".to_string()
                } else {
                    format!("FAIL: {}", failed.join(", "))
                }
            );
            (
                if r.passed() {
                    Status::Pass
                } else {
                    Status::GateFailed
                },
                s,
            )
        }
        Experiment::Render(spec) => super::render::run_study(spec, out, &mut timings)?,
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
    let exp = study::load(&args.spec)?;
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

/// The experiments `mcverify report` runs, in order (spec file names in the experiments folder).
pub const REPORT_EXPERIMENTS: &[&str] = &[
    "chi2.toml",
    "pointsets.toml",
    "convergence.toml",
    "convergence-lecture.toml",
    "render-cornell.toml",
    "render-small-light.toml",
    "render-ao-detail.toml",
];

/// `mcverify report`.
pub fn report(args: ReportArgs) -> anyhow::Result<Status> {
    let mut status = Status::Pass;
    let mut rows = Vec::new();
    for name in REPORT_EXPERIMENTS {
        let path = args.experiments.join(name);
        let exp = study::load(&path)?;
        exp.validate()
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let out = default_out(&path, &args.out);
        let t0 = Instant::now();
        let (s, summary) = run_experiment(&exp, &out)?;
        println!("{summary} ({:.1} s)", t0.elapsed().as_secs_f64());
        if s == Status::GateFailed {
            status = Status::GateFailed;
        }
        let dir = out
            .strip_prefix(&args.out)
            .unwrap_or(&out)
            .display()
            .to_string();
        rows.push((dir, summary));
    }
    let mut html = String::from(
        "<!doctype html><meta charset=utf-8><title>mcverify reports</title><style>body{font-family:sans-serif;margin:2em}</style>\n<h1>mcverify reports</h1>\n<ul>\n",
    );
    for (dir, summary) in &rows {
        let target = if Path::new(&args.out).join(dir).join("index.html").exists() {
            format!("{dir}/index.html")
        } else {
            format!("{dir}/result.json")
        };
        html.push_str(&format!(
            "<li><a href=\"{target}\">{dir}</a>: {}</li>\n",
            summary.replace('<', "&lt;")
        ));
    }
    html.push_str("</ul>\n");
    report::write_text(&args.out.join("index.html"), &html)?;
    println!("wrote {}", args.out.join("index.html").display());
    Ok(status)
}
