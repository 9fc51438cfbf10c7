//! `mcverify merge PARTS... -o DIR`: the partials of a sharded run into the `result.json` (and
//! plots) the unsharded run writes; and the `--shard` flag the running subcommands share.

use super::Status;
use mcverify::study::WriteOptions;
use mcverify::study::registry;
use mcverify::study::shard::{Shard, ShardArg};
use std::path::{Path, PathBuf};

// Arguments of `mcverify merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The partial files of every shard (`partial-*-of-*.json`), in any order.
    #[arg(required = true, value_name = "PARTS")]
    parts: Vec<PathBuf>,
    /// Output directory for result.json, run.json and plots.
    #[arg(short = 'o', long)]
    out: PathBuf,
    /// Skip the plots.
    #[arg(long)]
    no_plots: bool,
}

/// Merge, print what was read and written, and pass on the gate's verdict.
pub fn main(args: Args) -> anyhow::Result<Status> {
    let opts = WriteOptions {
        plots: !args.no_plots,
    };
    let (verdict, read) = registry::merge(&args.parts, &args.out, opts, &mut super::run::progress)?;
    println!("read {} partials in shard order:", read.len());
    for p in &read {
        println!("  {}", p.display());
    }
    println!("{}", verdict.summary);
    println!("wrote {}", args.out.display());
    Ok(super::run::gate(verdict.passed))
}

/// The shard a `--shard` argument names (for `auto`, from the job array's variables).
pub fn resolve(arg: ShardArg) -> anyhow::Result<Shard> {
    Ok(arg.resolve()?)
}

/// After a shard: where its partial went, and how to finish the run.
pub fn report_partial(shard: Shard, path: &Path) -> Status {
    println!(
        "shard {}/{} done: wrote {} (merge all {} with `mcverify merge <dir>/partial-*-of-{:05}.json -o <dir>`)",
        shard.m,
        shard.n,
        path.display(),
        shard.n,
        shard.n
    );
    Status::Pass
}
