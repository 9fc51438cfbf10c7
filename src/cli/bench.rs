//! `mcverify bench [chi2|points|render]`: benchmarks (timings are measured here, never in unit
//! tests). Without a subcommand: the whole benchmark of [`mcverify::study::bench`], which
//! `mcverify run experiments/bench.toml` runs too.

use super::Status;
use mcverify::stats::chi2::Config;
use mcverify::study::{self, bench, catalog, chi2};
use std::path::PathBuf;
use std::time::Instant;

// Arguments of `mcverify bench`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    target: Option<Target>,
    /// Output directory of the whole benchmark (bench.json, plots, summary.md).
    #[arg(long, default_value = "reports/bench")]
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
    Points(super::pointsets::BenchPointsArgs),
    /// Renderer: camera samples/s and rays/s for ao and direct, and BVH build times.
    Render(super::render::BenchRenderArgs),
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn bench_chi2(repeat: usize) -> anyhow::Result<Status> {
    let threads = rayon::current_num_threads();
    println!("mcverify bench chi2 ({threads} threads)");
    let case = catalog::correct_cases()
        .into_iter()
        .find(|c| c.id == "cosine_hemisphere")
        .expect("registered");
    let cfg = Config {
        samples: 1_000_000,
        alpha: 0.01,
        ..Config::default()
    };
    // The first run warms caches and the thread pool, as Mitsuba's numbers are for a warm kernel
    // cache; every run recomputes the cell integrals (the cache is per case, so use fresh cases).
    let mut times = Vec::new();
    for i in 0..repeat.max(1) + 1 {
        let fresh = catalog::correct_cases()
            .into_iter()
            .find(|c| c.id == "cosine_hemisphere")
            .expect("registered");
        let t = Instant::now();
        let o = fresh.run(&Config {
            seed: i as u64,
            ..cfg.clone()
        })?;
        if i > 0 {
            times.push(t.elapsed().as_secs_f64());
        }
        if !o.accepted && i > 0 {
            println!(
                "  note: seed {i} rejected ({}), expected about 1 % of the time",
                o.reason
            );
        }
    }
    let m = median(times.clone());
    println!(
        "cosine_hemisphere, 10^6 samples, 101 x 50 cells, whole test: median {:.2} ms, min {:.2} ms over {} runs",
        m * 1e3,
        times.iter().copied().fold(f64::INFINITY, f64::min) * 1e3,
        times.len()
    );
    // The two phases of that test, separately.
    {
        use glam::DVec3;
        use mcverify::stats::chi2::{MapSource, histogram};
        use mcverify::stats::domain::{Domain, DomainPoint, Grid, cell_integrals};
        let grid = Grid::new(Domain::Sphere, [101, 50])?;
        let src = MapSource::new(1, mcverify::warp::square_to_cosine_hemisphere);
        let (mut ts, mut ti) = (Vec::new(), Vec::new());
        for _ in 0..repeat.max(1) {
            let t = Instant::now();
            let h = histogram(&src, &grid, 1_000_000);
            ts.push(t.elapsed().as_secs_f64());
            std::hint::black_box(h);
            let t = Instant::now();
            let c = cell_integrals(&grid, &mcverify::support::Support::hemisphere(), |c| {
                mcverify::warp::square_to_cosine_hemisphere_pdf(DVec3::from_param(c))
            })?;
            ti.push(t.elapsed().as_secs_f64());
            std::hint::black_box(c.ok());
        }
        println!(
            "  of which: sampling + binning {:.2} ms, cell integrals {:.2} ms (medians)",
            median(ts) * 1e3,
            median(ti) * 1e3
        );
    }
    let n = 100_000_000u64;
    let t = Instant::now();
    case.run(&Config {
        samples: n,
        ..cfg.clone()
    })?;
    let dt = t.elapsed().as_secs_f64();
    println!(
        "cosine_hemisphere, 10^8 samples: {:.2} s = {:.1} M samples/s = {:.2} ns per sample per thread",
        dt,
        n as f64 / dt / 1e6,
        dt * threads as f64 / n as f64 * 1e9
    );
    let t = Instant::now();
    let r = chi2::run(&chi2::Spec::default())?;
    println!(
        "default gate suite: {} cases at 10^6 samples in {:.2} s ({})",
        r.cases.len(),
        t.elapsed().as_secs_f64(),
        if r.passed { "pass" } else { "FAIL" }
    );
    Ok(Status::Pass)
}

/// Run a benchmark.
pub fn main(args: Args) -> anyhow::Result<Status> {
    match args.target {
        None => {
            let exp = study::Experiment::new::<bench::Bench>(Box::default());
            let (status, summary) = super::run::run_experiment(&exp, &args.out)?;
            println!("{summary}");
            println!(
                "wrote {} (bench.json, summary.md, plots)",
                args.out.display()
            );
            Ok(status)
        }
        Some(Target::Chi2 { repeat }) => bench_chi2(repeat),
        Some(Target::Points(a)) => super::pointsets::bench_points(&a),
        Some(Target::Render(a)) => super::render::bench(a),
    }
}
