//! `points`, `discrepancy`, `analyze` and `pointsets`: sample sequences and point-set
//! analysis from the command line.

use super::Status;
use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use mcverify::sampler::points::{self, PointSet, parse_csv};
use mcverify::sampler::{SamplerKind, parse_strata};
use mcverify::stats::discrepancy::{Method, discrepancy};
use mcverify::study::pointsets as study;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Output format of `points`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// One point per line, comma-separated.
    Csv,
    /// A JSON object with the parameters and `points` as an array of arrays.
    Json,
}

// Which sampler (shared by several commands).
#[derive(Args, Debug, Clone)]
pub struct SamplerArgs {
    /// Sampler: independent, naive, grid, stratified, lhs, cmj, pmj02, halton, sobol, zsobol.
    #[arg(long)]
    pub sampler: String,
    /// Randomisation: halton none|offset|permute|owen (default permute); sobol none|xor|owen (default owen).
    #[arg(long)]
    pub randomize: Option<String>,
    /// Strata NXxNY for grid, stratified and cmj (default square: n must be a perfect square).
    #[arg(long)]
    pub strata: Option<String>,
}

impl SamplerArgs {
    fn kind(&self) -> anyhow::Result<SamplerKind> {
        let strata = self.strata.as_deref().map(parse_strata).transpose()?;
        Ok(SamplerKind::parse(
            &self.sampler,
            self.randomize.as_deref(),
            strata,
        )?)
    }
}

// `mcverify points`: write a point set.
#[derive(Args, Debug)]
pub struct PointsArgs {
    #[command(flatten)]
    sampler: SamplerArgs,
    /// Number of points.
    #[arg(long)]
    n: u64,
    /// Dimensions.
    #[arg(long, default_value_t = 2)]
    dims: u64,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Replicate (an independent randomisation; the renderer's pixel (replicate, 0)).
    #[arg(long, default_value_t = 0)]
    replicate: u32,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
    /// Output file (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Serialize)]
struct PointsJson<'a> {
    sampler: String,
    n: usize,
    dims: usize,
    seed: u64,
    replicate: u32,
    points: Vec<&'a [f64]>,
}

fn write_out(out: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match out {
        Some(p) => Ok(mcverify::output::write_text(p, text)?),
        None => {
            let mut so = std::io::stdout().lock();
            // A closed pipe (`| head`) is not an error worth a message.
            let _ = so.write_all(text.as_bytes());
            Ok(())
        }
    }
}

/// Run `points`.
pub fn points(a: &PointsArgs) -> anyhow::Result<Status> {
    let kind = a.sampler.kind()?;
    let ps = points::points(&kind, a.n, a.dims, a.seed, a.replicate)?;
    match a.format {
        Format::Csv => match a.out.as_deref() {
            Some(p) => mcverify::output::write_atomic(p, |w| ps.write_csv(w))?,
            None => {
                // A closed pipe (`| head`) ends the output quietly.
                let _ = ps.write_csv(std::io::BufWriter::new(std::io::stdout().lock()));
            }
        },
        Format::Json => {
            let j = PointsJson {
                sampler: kind.id(),
                n: ps.n,
                dims: ps.dims,
                seed: a.seed,
                replicate: a.replicate,
                points: ps.iter().collect(),
            };
            write_out(a.out.as_deref(), &(serde_json::to_string(&j)? + "\n"))?;
        }
    }
    Ok(Status::Pass)
}

fn read_points(path: &Path) -> anyhow::Result<PointSet> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read point file {}", path.display()))?;
    parse_csv(&text).with_context(|| format!("invalid point file {}", path.display()))
}

fn check_analyze_size(ps: &PointSet, command: &str) -> anyhow::Result<()> {
    if ps.n > study::MAX_ANALYZE_POINTS {
        bail!(
            "{} points: {command} is O(n^2) in the discrepancies; the limit is {}",
            ps.n,
            study::MAX_ANALYZE_POINTS
        );
    }
    Ok(())
}

fn parse_method(s: &str) -> anyhow::Result<Method> {
    Method::parse(s).with_context(|| {
        format!("unknown discrepancy method '{s}'; choose one of: l2-star, cd, wd, md")
    })
}

// `mcverify discrepancy`: one discrepancy of a CSV point file (the value is the last token).
#[derive(Args, Debug)]
pub struct DiscrepancyArgs {
    /// CSV file, one point per line, values in [0, 1).
    file: PathBuf,
    /// l2-star (the discrepancy) | cd | wd | md (squared, as SciPy returns them).
    #[arg(long, default_value = "cd")]
    method: String,
}

/// Run `discrepancy`.
pub fn discrepancy_cmd(a: &DiscrepancyArgs) -> anyhow::Result<Status> {
    let m = parse_method(&a.method)?;
    let ps = read_points(&a.file)?;
    check_analyze_size(&ps, "discrepancy")?;
    let v = discrepancy(&ps, m);
    println!("{} ({} points, {} dims): {v:e}", m.label(), ps.n, ps.dims);
    Ok(Status::Pass)
}

// `mcverify analyze`: discrepancies, net quality, stratification checks, scatter and spectrum of
// one or more point files.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// CSV files, one point per line, values in [0, 1) (`-` reads standard input). With several
    /// files (realisations of a randomised sampler) the spectra of dims 0-1 are averaged, as pbrt's
    /// pspec does, and the other measures are reported per file.
    #[arg(required = true, num_args = 1..)]
    files: Vec<PathBuf>,
    /// Output directory (default target/mcverify/analyze/<file stem>, or .../average for
    /// several files).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Spectrum frequencies |k| <= K.
    #[arg(long, default_value_t = 32)]
    k: u32,
}

/// Read a point file, or standard input for `-`.
fn read_points_or_stdin(path: &Path) -> anyhow::Result<PointSet> {
    if path.as_os_str() == "-" {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin().lock(), &mut text)
            .context("cannot read points from standard input")?;
        return parse_csv(&text).context("invalid points on standard input");
    }
    read_points(path)
}

/// Run `analyze` (the measuring is [`study::analyze`]; several files: [`study::mean_spectrum`]).
pub fn analyze(a: &AnalyzeArgs) -> anyhow::Result<Status> {
    if a.k == 0 || a.k > study::MAX_ANALYZE_K {
        bail!("--k {} is out of range 1..={}", a.k, study::MAX_ANALYZE_K);
    }
    if a.files.iter().filter(|f| f.as_os_str() == "-").count() > 1 {
        bail!("'-' (standard input) may be given once");
    }
    let mut analyses = Vec::with_capacity(a.files.len());
    for file in &a.files {
        let ps = read_points_or_stdin(file)?;
        check_analyze_size(&ps, "analyze")?;
        let name = if file.as_os_str() == "-" {
            "-".to_string()
        } else {
            file.display().to_string()
        };
        analyses
            .push(study::analyze(&ps, &name, a.k).with_context(|| format!("analyzing {name}"))?);
    }
    let stem = match a.files.as_slice() {
        [one] if one.as_os_str() == "-" => "stdin".to_string(),
        [one] => one
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "points".into()),
        _ => "average".to_string(),
    };
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/mcverify/analyze").join(&stem));
    for analysis in &analyses {
        print_analysis(analysis);
    }
    if let [one] = analyses.as_slice() {
        study::write_analysis(&dir, &stem, one)?;
    } else {
        let mean = study::mean_spectrum(&analyses);
        study::write_analyses(&dir, &stem, &analyses, mean.as_ref())?;
        match &mean {
            Some(m) => println!(
                "spectrum of dims 0-1 averaged over {} of {} files: low-frequency power (0<|k|<=8) {:.3}, peak {:.3} at ({}, {})",
                m.averaged,
                analyses.len(),
                m.low_frequency_power,
                m.peak_power.0,
                m.peak_power.1,
                m.peak_power.2
            ),
            None => println!("no file has 2 dimensions: no spectrum to average"),
        }
    }
    println!("  wrote {}", dir.display());
    Ok(Status::Pass)
}

fn print_analysis(analysis: &study::Analysis) {
    println!(
        "{}: {} points in {} dimensions",
        analysis.file, analysis.n, analysis.dims
    );
    for m in Method::ALL {
        println!("  {:<10} {:e}", m.label(), analysis.discrepancy[m.name()]);
    }
    if let Some(d) = analysis.star_discrepancy {
        println!(
            "  {:<10} {d:e} (exact, open and closed anchored boxes)",
            "star D*"
        );
    }
    if let Some((t, m)) = analysis.net_t {
        println!(
            "  first 2^{m} points of dims 0-1: a (t={t}, m={m}, 2)-net in base 2{}",
            if t == 0 { " (optimal)" } else { "" }
        );
    }
    if let Some(worst) = analysis.projection_t.iter().max_by_key(|p| p.t)
        && analysis.dims > 2
    {
        let best = analysis.projection_t.iter().map(|p| p.t).min().unwrap_or(0);
        println!(
            "  2D projections as (t, m, 2)-nets: t from {best} to {} (worst: dims {}-{})",
            worst.t, worst.a, worst.b
        );
    }
    if let Some(t) = analysis.t_value {
        println!(
            "  whole set: a (t={t}, m={}, {})-net in base 2",
            analysis.n.ilog2(),
            analysis.dims
        );
    }
    for c in &analysis.latin {
        println!("  Latin {}: {}", c.check, if c.pass { "yes" } else { "no" });
    }
    for c in analysis.strata.iter().chain(&analysis.halton_boxes) {
        println!(
            "  {}: {}",
            c.check,
            if c.pass { "one point each" } else { "no" }
        );
    }
    if let Some(w) = &analysis.worst_projection {
        println!(
            "  worst 2D projection: dims ({}, {}) CD^2 = {:e}",
            w.a, w.b, w.value
        );
    }
    if let Some(l) = analysis.low_frequency_power {
        println!("  low-frequency power (0<|k|<=8): {l:.3} (1 = independent points)");
    }
}

// `mcverify pointsets`: run the point-set study and write its report.
#[derive(Args, Debug)]
pub struct PointsetsArgs {
    /// Spec file.
    #[arg(default_value = "experiments/pointsets.toml")]
    spec: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "target/mcverify/pointsets")]
    out: PathBuf,
}

/// Run `pointsets`.
pub fn pointsets(a: &PointsetsArgs) -> anyhow::Result<Status> {
    let spec = mcverify::study::load_kind::<study::Pointsets>(&a.spec, Default::default())?;
    let r = mcverify::study::execute::<study::Pointsets>(
        &spec,
        &a.out,
        Default::default(),
        &mut super::run::progress,
    )?
    .result;
    for g in &r.gates {
        println!(
            "{} {}: {}",
            if g.pass { "PASS" } else { "FAIL" },
            g.name,
            g.detail
        );
    }
    println!("wrote {}", a.out.display());
    Ok(if r.passed() {
        Status::Pass
    } else {
        Status::GateFailed
    })
}
