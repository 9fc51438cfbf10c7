//! `points`, `discrepancy`, `analyze`, `pointsets` and `bench points`: sample sequences and point-set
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
    /// Sampler: independent, naive, grid, stratified, lhs, cmj, halton, sobol.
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
        Some(p) => Ok(mcverify::report::write_text(p, text)?),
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
            Some(p) => mcverify::report::write_atomic(p, |w| ps.write_csv(w))?,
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

// `mcverify analyze`: discrepancies, stratification checks, scatter and spectrum of a point file.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// CSV file, one point per line, values in [0, 1).
    file: PathBuf,
    /// Output directory (default reports/analyze/<file stem>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Spectrum frequencies |k| <= K.
    #[arg(long, default_value_t = 32)]
    k: u32,
}

/// Run `analyze` (the measuring is [`study::analyze`]).
pub fn analyze(a: &AnalyzeArgs) -> anyhow::Result<Status> {
    if a.k == 0 || a.k > study::MAX_ANALYZE_K {
        bail!("--k {} is out of range 1..={}", a.k, study::MAX_ANALYZE_K);
    }
    let ps = read_points(&a.file)?;
    check_analyze_size(&ps, "analyze")?;
    let stem = a
        .file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "points".into());
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports/analyze").join(&stem));
    let analysis = study::analyze(&ps, &a.file.display().to_string(), a.k)?;
    study::write_analysis(&dir, &stem, &analysis)?;
    print_analysis(&analysis);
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
    if let Some((t, m)) = analysis.net_t {
        println!(
            "  first 2^{m} points of dims 0-1: a (t={t}, m={m}, 2)-net in base 2{}",
            if t == 0 { " (optimal)" } else { "" }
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
    #[arg(long, default_value = "reports/pointsets")]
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

// Options of `bench points`.
#[derive(Args, Debug)]
pub struct BenchPointsArgs {
    /// Values generated per measurement (points = values / dims).
    #[arg(long, default_value_t = 1 << 25)]
    values: u64,
    /// Dimensions of the generated sets (comma-separated).
    #[arg(long, default_value = "2,16")]
    dims: String,
    /// Repetitions per measurement (the best is reported).
    #[arg(long, default_value_t = 5)]
    repeats: u32,
    /// Exit 1 if a target is missed (>= 1e8 values/s for independent, halton-permute, sobol-owen
    /// in 2D; L2-star of 4096 2D points < 50 ms).
    #[arg(long)]
    check: bool,
    /// Also write the figures as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Serialize)]
struct BenchReport {
    threads: usize,
    generation: Vec<mcverify::study::bench::SamplerRate>,
    discrepancy: Vec<mcverify::study::bench::DiscrepancyTime>,
}

/// Run `bench points` (the measuring is [`mcverify::study::bench::sampler_rates`]).
pub fn bench_points(b: &BenchPointsArgs) -> anyhow::Result<Status> {
    use mcverify::study::bench;
    if b.values == 0 || b.values > points::MAX_VALUES {
        bail!(
            "--values {}: out of range 1..={} (the materialised set must fit in memory)",
            b.values,
            points::MAX_VALUES
        );
    }
    let dims: Vec<u64> = b
        .dims
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<u64>()
                .with_context(|| format!("--dims: '{t}' is not a number"))
        })
        .collect::<anyhow::Result<_>>()?;
    if dims.contains(&0) {
        bail!("--dims: dimensions must be positive");
    }
    println!(
        "point generation, {} rayon threads, best of {}:",
        rayon::current_num_threads(),
        b.repeats
    );
    println!(
        "{:<18} {:>5} {:>12} {:>10} {:>14} {:>14}",
        "sampler", "dims", "values", "ms", "values/s", "into memory"
    );
    let rows = bench::sampler_rates(
        b.values,
        &dims,
        bench::Repeat::times(b.repeats),
        true,
        &mut |row| {
            println!(
                "{:<18} {:>5} {:>12} {:>10.2} {:>14.3e} {:>14.3e}",
                row.sampler,
                row.dims,
                row.values,
                row.streaming.best * 1e3,
                row.values_per_second,
                row.materialised_values_per_second.unwrap_or(f64::NAN)
            );
        },
    )?;
    println!("\ndiscrepancy, 2D, O(n^2 d) (best of {}):", b.repeats);
    let drows =
        bench::discrepancy_times(&[(1024, 2), (4096, 2), (16384, 2), (4096, 8)], b.repeats)?;
    for r in &drows {
        let label = Method::parse(&r.method).map_or(r.method.clone(), |m| m.label().to_string());
        println!(
            "{:>7} points {:>2}D {:<10} {:>9.2} ms",
            r.n,
            r.dims,
            label,
            r.time.best * 1e3
        );
    }
    if let Some(r) = drows
        .iter()
        .find(|r| r.n == 16384 && r.dims == 2 && r.method == "l2-star")
    {
        // O(n^2 d): time scales as n^2 from the largest measurement.
        let at = |secs: f64| (secs / r.time.best).sqrt() * r.n as f64;
        println!(
            "L2-star is O(n^2 d) (n(n-1)/2 pair terms): 4x per doubling of n; 2D takes 1 s at n ~ {:.0} and 60 s at n ~ {:.0} on these threads",
            at(1.0),
            at(60.0)
        );
    }
    let mut failed = Vec::new();
    for id in ["independent", "halton-permute", "sobol-owen"] {
        if let Some(r) = rows.iter().find(|r| r.sampler == id && r.dims == 2)
            && r.values_per_second < 1e8
        {
            failed.push(format!("{id}: {:.3e} values/s < 1e8", r.values_per_second));
        }
    }
    if let Some(r) = drows
        .iter()
        .find(|r| r.n == 4096 && r.dims == 2 && r.method == "l2-star")
        && r.time.best >= 0.05
    {
        failed.push(format!(
            "L2-star 4096x2: {:.1} ms >= 50 ms",
            r.time.best * 1e3
        ));
    }
    if let Some(p) = &b.json {
        let rep = BenchReport {
            threads: rayon::current_num_threads(),
            generation: rows,
            discrepancy: drows,
        };
        mcverify::report::write_json(p, &rep)?;
    }
    if failed.is_empty() {
        println!(
            "\ntargets met (>= 1e8 values/s for independent, halton-permute, sobol-owen in 2D; L2-star 4096x2 < 50 ms)"
        );
        Ok(Status::Pass)
    } else {
        for f in &failed {
            println!("MISSED {f}");
        }
        Ok(if b.check {
            Status::GateFailed
        } else {
            Status::Pass
        })
    }
}
