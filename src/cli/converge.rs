//! `mcverify converge`: the convergence study, and with `--gate` its CI-scale gate.

use super::Status;
use mcverify::study::convergence::{Convergence, Spec};
use mcverify::study::shard::run_shard;
use mcverify::study::{Executed, WriteOptions, execute};
use std::path::PathBuf;
use std::time::Instant;

// Arguments of `mcverify converge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run the CI-scale gate (every default sampler, PMJ02 included, on smooth, discontinuous,
    /// axis-aligned and diagonal step, 6D and 8D integrands, 96 replicates, N up to 16384)
    /// instead of the default study.
    #[arg(long)]
    gate: bool,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print every record and series as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Skip the plots.
    #[arg(long)]
    no_plots: bool,
    /// Run only shard m of n (`m/n`, 0 <= m < n; `auto` from a Slurm job array, `auto/N` from a
    /// Kubernetes Indexed Job of N completions) and write its partial into the output directory;
    /// `mcverify merge` joins the partials.
    #[arg(long, value_name = "m/n|auto")]
    shard: Option<mcverify::study::shard::ShardArg>,
}

/// Run the study.
pub fn main(args: Args) -> anyhow::Result<Status> {
    let t0 = Instant::now();
    let spec = Spec {
        seed: args.seed,
        ..if args.gate {
            Spec::gate()
        } else {
            Spec::default()
        }
    };
    let out = args.out.unwrap_or_else(|| {
        PathBuf::from(if args.gate {
            "target/mcverify/convergence-gate"
        } else {
            "target/mcverify/convergence"
        })
    });
    if let Some(arg) = args.shard {
        let shard = super::merge::resolve(arg)?;
        let path = run_shard::<Convergence>(&spec, shard, &out, &mut super::run::progress)?;
        return Ok(super::merge::report_partial(shard, &path));
    }
    let opts = WriteOptions {
        plots: !args.no_plots,
    };
    let Executed { result: r, .. } =
        execute::<Convergence>(&spec, &out, opts, &mut super::run::progress)?;
    let elapsed = t0.elapsed().as_secs_f64();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{:<16} {:<18} {:>8} {:>18} {:>8} {:>16}  verdict",
            "sampler", "integrand", "slope", "99% interval", "theory", "band"
        );
        for s in &r.series {
            println!(
                "{:<16} {:<18} {:>8} {:>18} {:>8} {:>16}  {}",
                s.sampler,
                s.integrand,
                s.slope.map_or("-".into(), |v| format!("{v:.3}")),
                s.slope_interval
                    .map_or("-".into(), |[a, b]| format!("[{a:.2}, {b:.2}]")),
                s.expected.map_or("-".into(), |v| format!("{v}")),
                s.band.map_or("-".into(), |[a, b]| format!("[{a}, {b}]")),
                if s.slope_ok && s.bias_ok {
                    "ok"
                } else {
                    "FAIL"
                }
            );
        }
        for c in &r.exact_checks {
            println!(
                "exact check {}: RMSE sqrt(N) should be {:.4}; pooled z = {:.2} ({})",
                c.integrand,
                c.expected,
                c.z,
                if c.ok { "ok" } else { "FAIL" }
            );
        }
        println!(
            "{} series in {:.2} s: {}",
            r.series.len(),
            elapsed,
            if r.passed {
                "PASS".to_string()
            } else {
                format!("FAIL: {}", r.failures.join("; "))
            }
        );
    }
    Ok(if r.passed {
        Status::Pass
    } else {
        Status::GateFailed
    })
}
