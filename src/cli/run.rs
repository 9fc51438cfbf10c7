//! `mcverify run SPEC.toml` (one experiment) and `mcverify report` (the main job: every default
//! experiment, then `reports/index.html`).

use super::Status;
use mcverify::report;
use mcverify::study::{self, Experiment};
use std::path::{Path, PathBuf};
use std::time::Instant;

// Arguments of `mcverify run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The experiment spec (TOML with a `kind` field).
    spec: PathBuf,
    /// Output directory (default: `target/mcverify/<spec file stem>`, a scratch directory: only
    /// `mcverify report` or an explicit `--out` writes the committed `reports/`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Which of the spec's `[scale.*]` overrides to apply.
    #[arg(long, default_value = "quick")]
    scale: study::Scale,
    /// Run only shard m of n (`m/n`, 0 <= m < n; `auto` from a Slurm job array, `auto/N` from a
    /// Kubernetes Indexed Job of N completions) and write its partial into the output directory;
    /// `mcverify merge` joins the partials.
    #[arg(long, value_name = "m/n|auto")]
    shard: Option<mcverify::study::shard::ShardArg>,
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
    /// Also re-run the kinds whose results are timings of this machine (the benchmark); without
    /// it their last committed results are linked as they are.
    #[arg(long)]
    bench: bool,
}

/// `Pass` when `passed`, else `GateFailed`.
pub fn gate(passed: bool) -> Status {
    if passed {
        Status::Pass
    } else {
        Status::GateFailed
    }
}

/// Progress lines of a run go to stderr (stdout carries the summary and tables).
pub fn progress(line: &str) {
    eprintln!("{line}");
}

/// Run one experiment into `out`; returns its status and a one-line summary.
pub fn run_experiment(exp: &Experiment, out: &Path) -> anyhow::Result<(Status, String)> {
    let v = exp.execute(out, study::WriteOptions::default(), &mut progress)?;
    Ok((gate(v.passed), v.summary))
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
        .unwrap_or_else(|| default_out(&args.spec, Path::new(super::SCRATCH)));
    if let Some(arg) = args.shard {
        let shard = super::merge::resolve(arg)?;
        let path = exp.run_shard(shard, &out, &mut progress)?;
        return Ok(super::merge::report_partial(shard, &path));
    }
    let (status, summary) = run_experiment(&exp, &out)?;
    println!("{summary}");
    println!("wrote {}", out.display());
    Ok(status)
}

/// The spec files of `dir` in report order: by kind in registry order (an unreadable spec last,
/// so that parsing names it), then by file name.
fn report_specs(dir: &Path, scale: study::Scale) -> anyhow::Result<Vec<(PathBuf, Experiment)>> {
    let rd = std::fs::read_dir(dir)
        .map_err(|e| anyhow::anyhow!("cannot read experiments folder {}: {e}", dir.display()))?;
    let mut names: Vec<String> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    if names.is_empty() {
        anyhow::bail!("no experiment specs (*.toml) in {}", dir.display());
    }
    names.sort();
    // Parse every spec first: a typo in the last one is reported before an hour of work.
    let mut specs = names
        .into_iter()
        .map(|n| -> anyhow::Result<(PathBuf, Experiment)> {
            let p = dir.join(n);
            let exp = study::load_scaled(&p, scale)?;
            exp.validate()
                .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            Ok((p, exp))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let stem = |p: &Path| p.file_stem().map(|s| s.to_string_lossy().to_string());
    specs.sort_by_key(|(p, e)| (study::registry::rank(e.kind()), stem(p)));
    Ok(specs)
}

/// The index's row of one experiment written into `out` under the report root `root`.
fn index_row(
    root: &Path,
    out: &Path,
    spec: &Path,
    exp: &Experiment,
    passed: bool,
    summary: String,
) -> report::index::Row {
    report::index::Row {
        dir: out.strip_prefix(root).unwrap_or(out).display().to_string(),
        spec: spec.display().to_string(),
        kind: exp.kind().to_string(),
        passed,
        summary,
    }
}

/// `mcverify report`.
pub fn report(args: ReportArgs) -> anyhow::Result<Status> {
    let specs = report_specs(&args.experiments, args.scale)?;
    let mut status = Status::Pass;
    let mut rows = Vec::new();
    let t_all = Instant::now();
    for (k, (path, exp)) in specs.iter().enumerate() {
        let out = default_out(path, &args.out);
        let volatile = study::registry::entry(exp.kind()).is_some_and(|e| e.volatile);
        if volatile && !args.bench {
            println!(
                "[{}/{}] {}: timings, not re-run (--bench re-runs it)",
                k + 1,
                specs.len(),
                path.display()
            );
            if out.is_dir() {
                let summary = "timings of the machine that last ran `mcverify report --bench` (a plain report leaves them alone)";
                rows.push(index_row(&args.out, &out, path, exp, true, summary.into()));
            }
            continue;
        }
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
        rows.push(index_row(
            &args.out,
            &out,
            path,
            exp,
            s == Status::Pass,
            summary,
        ));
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
