//! `mcverify bench [chi2|points|render]`: benchmarks (timings are measured here, never in unit
//! tests). Without a subcommand: the whole benchmark of [`mcverify::study::bench`], which
//! `mcverify run experiments/bench.toml` runs too. Each subcommand parses its flags, calls its
//! measurement in `study::bench` and prints the figures.

use super::Status;
use anyhow::{Context, bail};
use clap::Args as ClapArgs;
use mcverify::sampler::points;
use mcverify::stats::discrepancy::Method;
use mcverify::study::bench::{self, cosine, render::PROCEDURAL};
use mcverify::study::{Executed, WriteOptions, execute};
use std::path::PathBuf;

// Arguments of `mcverify bench`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    target: Option<Target>,
    /// Output directory of the whole benchmark (bench.json, plots, summary.md).
    #[arg(long, default_value = "target/mcverify/bench")]
    out: PathBuf,
}

#[derive(clap::Subcommand, Debug)]
enum Target {
    /// Chi-square harness: one cosine-hemisphere test at 10^6 samples (the comparison with
    /// Mitsuba 3), sampling throughput, and the whole default gate suite.
    Chi2 {
        /// Repetitions of the 10^6-sample test (the median is reported).
        #[arg(long, default_value_t = 30)]
        repeat: usize,
    },
    /// Point generation throughput per sampler, and discrepancy timings.
    Points(BenchPointsArgs),
    /// Renderer: camera samples/s and rays/s for ao and direct, and BVH build times.
    Render(BenchRenderArgs),
}

// Options of `bench points`.
#[derive(ClapArgs, Debug)]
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

// Arguments of `mcverify bench render`.
#[derive(ClapArgs, Debug)]
pub struct BenchRenderArgs {
    /// The scene to time (default: the shipped Cornell box).
    #[arg(long, default_value = "experiments/scenes/cornell-box/cornell_box.xml")]
    pub scene: PathBuf,
    /// A large mesh scene whose BVH build is timed too.
    #[arg(long, default_value = "experiments/scenes/ao-detail/ao_detail.xml")]
    pub mesh_scene: PathBuf,
    /// Film size (square).
    #[arg(long, default_value_t = 256)]
    pub res: u32,
    /// Samples per pixel per timed render.
    #[arg(long, default_value_t = 64)]
    pub spp: u32,
    /// Timed repetitions (the best is reported).
    #[arg(long, default_value_t = 3)]
    pub repeat: u32,
    /// Also time the BVH build of a procedural mesh of this many triangles (0: skip).
    #[arg(long, default_value_t = 1_000_000)]
    pub big_mesh: usize,
    /// Write the figures as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// `mcverify bench chi2` (the measuring is [`mcverify::study::bench::cosine_bench`]).
fn bench_chi2(repeat: usize) -> anyhow::Result<Status> {
    let threads = rayon::current_num_threads();
    println!("mcverify bench chi2 ({threads} threads)");
    let b = bench::cosine_bench(repeat)?;
    for (seed, reason) in &b.rejected {
        println!("  note: seed {seed} rejected ({reason}), expected about 1 % of the time");
    }
    let ms = |v: &[f64]| cosine::median(v) * 1e3;
    println!(
        "{}, 10^6 samples, {} x {} cells, whole test: median {:.2} ms, min {:.2} ms over {} runs",
        cosine::CASE,
        b.resolution[0],
        b.resolution[1],
        ms(&b.whole_test),
        b.whole_test.iter().copied().fold(f64::INFINITY, f64::min) * 1e3,
        b.whole_test.len()
    );
    println!(
        "  of which: sampling + binning {:.2} ms, cell integrals {:.2} ms (medians)",
        ms(&b.sampling_binning),
        ms(&b.cell_integrals)
    );
    let (n, dt) = (cosine::BIG_SAMPLES, b.big_seconds);
    println!(
        "{}, 10^8 samples: {:.2} s = {:.1} M samples/s = {:.2} ns per sample per thread",
        cosine::CASE,
        dt,
        n as f64 / dt / 1e6,
        dt * b.threads as f64 / n as f64 * 1e9
    );
    println!(
        "default gate suite: {} cases at 10^6 samples in {:.2} s ({})",
        b.suite_cases,
        b.suite_seconds,
        if b.suite_passed { "pass" } else { "FAIL" }
    );
    Ok(Status::Pass)
}

/// `mcverify bench points` (the measuring is [`mcverify::study::bench::points_bench`]).
fn bench_points(b: &BenchPointsArgs) -> anyhow::Result<Status> {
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
    let rep = bench::points_bench(b.values, &dims, b.repeats, &mut |row| {
        println!(
            "{:<18} {:>5} {:>12} {:>10.2} {:>14.3e} {:>14.3e}",
            row.sampler,
            row.dims,
            row.values,
            row.streaming.best * 1e3,
            row.values_per_second,
            row.materialised_values_per_second.unwrap_or(f64::NAN)
        );
    })?;
    println!("\ndiscrepancy, 2D, O(n^2 d) (best of {}):", b.repeats);
    for r in &rep.discrepancy {
        let label = Method::parse(&r.method).map_or(r.method.clone(), |m| m.label().to_string());
        println!(
            "{:>7} points {:>2}D {:<10} {:>9.2} ms",
            r.n,
            r.dims,
            label,
            r.time.best * 1e3
        );
    }
    if let Some(at) = rep.l2_star_points_in(&[1.0, 60.0]) {
        println!(
            "L2-star is O(n^2 d) (n(n-1)/2 pair terms): 4x per doubling of n; 2D takes 1 s at n ~ {:.0} and 60 s at n ~ {:.0} on these threads",
            at[0], at[1]
        );
    }
    let failed = rep.missed_targets();
    if let Some(p) = &b.json {
        mcverify::output::write_json(p, &rep)?;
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

/// `mcverify bench render` (the measuring is [`mcverify::study::bench::render_bench`]).
fn bench_render(a: BenchRenderArgs) -> anyhow::Result<Status> {
    mcverify::render::check_image_size(a.res, a.res, a.spp)
        .map_err(|e| anyhow::anyhow!("--res/--spp: {e}"))?;
    if a.big_mesh > bench::MAX_BIG_MESH {
        bail!(
            "--big-mesh {}: above the limit of {} triangles",
            a.big_mesh,
            bench::MAX_BIG_MESH
        );
    }
    let threads = rayon::current_num_threads();
    let rep = bench::render_bench(&bench::RenderBenchSpec {
        scene: a.scene,
        mesh_scene: a.mesh_scene,
        res: a.res,
        spp: a.spp,
        repeat: a.repeat,
        big_mesh: a.big_mesh,
    })?;
    for line in &rep.renders {
        println!(
            "{:<20} {}x{} {:>4} spp {} threads: {:>8.3} s  {:>7.2} M camera samples/s  {:>7.2} M rays/s  {:>7} M camera samples per CPU-second",
            line.integrator,
            line.width,
            line.height,
            line.spp,
            threads,
            line.time.best,
            line.camera_samples_per_s / 1e6,
            line.rays_per_s / 1e6,
            line.camera_samples_per_cpu_s
                .map_or("-".to_string(), |c| format!("{:.2}", c / 1e6))
        );
    }
    for (name, n, t) in &rep.bvh {
        if name == PROCEDURAL {
            println!("BVH build {name}: {n} triangles in {:.1} ms", t * 1e3);
        } else {
            println!("BVH build {name}: {n} primitives in {:.2} ms", t * 1e3);
        }
    }
    if let Some(j) = &a.json {
        mcverify::output::write_json(j, &rep)?;
    }
    Ok(Status::Pass)
}

/// Run a benchmark.
pub fn main(args: Args) -> anyhow::Result<Status> {
    match args.target {
        None => {
            let Executed { verdict, .. } = execute::<bench::Bench>(
                &Box::default(),
                &args.out,
                WriteOptions::default(),
                &mut super::run::progress,
            )?;
            println!("{}", verdict.summary);
            println!(
                "wrote {} (bench.json, summary.md, plots)",
                args.out.display()
            );
            Ok(if verdict.passed {
                Status::Pass
            } else {
                Status::GateFailed
            })
        }
        Some(Target::Chi2 { repeat }) => bench_chi2(repeat),
        Some(Target::Points(a)) => bench_points(&a),
        Some(Target::Render(a)) => bench_render(a),
    }
}
