//! Subcommands. Each file parses its arguments, calls the library and prints; the library does
//! the work and never prints or exits.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod render;

/// How a successful command ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Everything passed (exit 0).
    Pass,
    /// A gate failed (exit 1).
    GateFailed,
}

#[derive(Parser)]
#[command(name = "mcverify", version, about = "Proves Monte Carlo sampling code right and measures how well it converges")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a Mitsuba-XML scene with ao or direct lighting.
    Render(render::RenderArgs),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(Bench),
    /// Run an experiment spec (experiments/*.toml) and write its report.
    Run {
        /// The spec file.
        spec: std::path::PathBuf,
        /// Where reports go.
        #[arg(long, default_value = "reports")]
        out: std::path::PathBuf,
    },
}

#[derive(Subcommand)]
enum Bench {
    /// Renderer throughput (camera samples/s, rays/s) and BVH build time.
    Render(render::BenchRenderArgs),
}

/// Dispatch a spec on its `kind` field.
fn run_spec(spec: &std::path::Path, out: &std::path::Path) -> anyhow::Result<Status> {
    let text = std::fs::read_to_string(spec).map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", spec.display()))?;
    let value: toml::Value = toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", spec.display()))?;
    match value.get("kind").and_then(|k| k.as_str()) {
        Some("render") => render::run_study(spec, out),
        other => anyhow::bail!("{}: field 'kind': unknown experiment kind {other:?} (known: \"render\")", spec.display()),
    }
}

/// Parse the command line, run, and map the outcome to an exit code (errors print and exit 2).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: anyhow::Result<Status> = match cli.command {
        Command::Render(a) => render::run(a),
        Command::Bench(Bench::Render(a)) => render::bench(a),
        Command::Run { spec, out } => run_spec(&spec, &out),
    };
    match result {
        Ok(Status::Pass) => ExitCode::SUCCESS,
        Ok(Status::GateFailed) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
