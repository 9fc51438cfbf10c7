//! `mcverify chi2`: the chi-square gate over the registered warps and planted bugs.

use super::Status;
use mcverify::stats::chi2::{Cells, Precision};
use mcverify::study::chi2::{Chi2, Spec, SuiteResult};
use mcverify::study::shard::run_shard;
use mcverify::study::{Executed, WriteOptions, execute};
use std::io::Write as _;
use std::path::PathBuf;

// Arguments of `mcverify chi2`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Warp id, name or glob to test (repeatable; default: every registered warp and planted bug).
    #[arg(long = "warp", value_name = "ID")]
    warps: Vec<String>,
    /// Samples per test.
    #[arg(long, default_value_t = 1_000_000)]
    samples: u64,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Family-wise false-alarm rate (Sidak-corrected per test).
    #[arg(long, default_value_t = 0.01)]
    alpha: f64,
    /// Precision of the code under test (`f64` or `f32`): floors under the tolerances.
    #[arg(long, default_value = "f64", value_parser = parse_precision)]
    precision: Precision,
    /// Where the cells lie: `equal_probability` (the default, the resolution rule: equal
    /// probability along each axis under the claimed density, inside the support's box, the
    /// same for every warp, tested at two resolutions) or `equal_area`.
    #[arg(long, default_value = "equal_probability", value_parser = parse_cells)]
    cells: Cells,
    /// Leave out the planted bugs.
    #[arg(long)]
    no_planted: bool,
    /// Output directory for result.json, run.json and plots.
    #[arg(long, default_value = "target/mcverify/chi2")]
    out: PathBuf,
    /// Skip the plots.
    #[arg(long)]
    no_plots: bool,
    /// Print the run as JSON on stdout instead of a table.
    #[arg(long)]
    json: bool,
    /// Run only shard m of n (`m/n`, 0 <= m < n; `auto` from a Slurm job array, `auto/N` from a
    /// Kubernetes Indexed Job of N completions) and write its partial into the output directory;
    /// `mcverify merge` joins the partials.
    #[arg(long, value_name = "m/n|auto")]
    shard: Option<mcverify::study::shard::ShardArg>,
}

fn parse_cells(s: &str) -> Result<Cells, String> {
    Cells::parse(s)
        .ok_or_else(|| format!("cells = {s:?} must be \"equal_area\" or \"equal_probability\""))
}

fn parse_precision(s: &str) -> Result<Precision, String> {
    Precision::parse(s).ok_or_else(|| format!("precision = {s:?} must be \"f64\" or \"f32\""))
}

fn fmt_opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("-".into(), |x| {
        if x != 0.0 && x.abs() < 1e-3 {
            format!("{x:.2e}")
        } else {
            format!("{x:.prec$}")
        }
    })
}

/// The suite as a table (printed in one write: each line written to a pipe wakes the reader).
pub fn table(r: &SuiteResult) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<58} {:>8} {:>10} {:>6} {:>10}  verdict",
        "case", "planted", "chi2", "dof", "p"
    );
    for c in &r.cases {
        let o = &c.outcome;
        let name: String = if o.name.chars().count() > 58 {
            o.name.chars().take(55).chain("...".chars()).collect()
        } else {
            o.name.clone()
        };
        let verdict = match (c.pass, o.accepted) {
            (true, true) => "pass (accepted)",
            (true, false) => "pass (rejected)",
            (false, true) => "FAIL (planted bug accepted)",
            (false, false) => "FAIL (rejected)",
        };
        let _ = writeln!(
            s,
            "{:<58} {:>8} {:>10} {:>6} {:>10}  {verdict}",
            name,
            if c.planted { "yes" } else { "" },
            fmt_opt(o.statistic, 1),
            o.dof.map_or("-".into(), |d| d.to_string()),
            fmt_opt(o.p_value, 4)
        );
        if !c.pass || (c.planted && o.p_value.is_none_or(|p| p >= o.alpha)) {
            let _ = writeln!(s, "    {}", o.reason);
        }
    }
    if let Some(b) = &r.bsdf {
        for m in &b.models {
            let verdict = match (m.pass, m.planted) {
                (true, false) => "pass (accepted)".to_string(),
                (true, true) => format!("pass (rejected: {})", m.check.as_deref().unwrap_or("")),
                (false, _) => format!("FAIL: {}", m.reason),
            };
            let _ = writeln!(
                s,
                "bsdf {:<53} {:>8}  {verdict}",
                m.name,
                if m.planted { "yes" } else { "" }
            );
        }
    }
    let _ = writeln!(
        s,
        "{} cases ({} planted), alpha = {} family-wise, {:.3e} per test: {}",
        r.cases.len(),
        r.cases.iter().filter(|c| c.planted).count(),
        r.alpha,
        r.alpha_per_test,
        if r.passed {
            "PASS".to_string()
        } else {
            format!("FAIL ({} cases)", r.failures.len())
        }
    );
    s
}

/// Run the gate.
pub fn main(args: Args) -> anyhow::Result<Status> {
    let spec = Spec {
        samples: args.samples,
        seed: args.seed,
        alpha: args.alpha,
        warps: if args.warps.is_empty() {
            vec!["*".into()]
        } else {
            args.warps.clone()
        },
        planted: !args.no_planted,
        resolution: None,
        precision: args.precision,
        cells: args.cells,
    };
    if let Some(arg) = args.shard {
        let shard = super::merge::resolve(arg)?;
        let path = run_shard::<Chi2>(&spec, shard, &args.out, &mut super::run::progress)?;
        return Ok(super::merge::report_partial(shard, &path));
    }
    let opts = WriteOptions {
        plots: !args.no_plots,
    };
    let Executed { result, .. } =
        execute::<Chi2>(&spec, &args.out, opts, &mut super::run::progress)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        let mut text = table(&result);
        text.push_str(&format!(
            "wrote {}\n",
            args.out.join("result.json").display()
        ));
        // One write for the whole table (see `table`).
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())?;
        out.flush()?;
    }
    Ok(if result.passed {
        Status::Pass
    } else {
        Status::GateFailed
    })
}
