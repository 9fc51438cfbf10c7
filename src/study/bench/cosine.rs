//! `mcverify bench chi2`: the cosine-hemisphere chi-square test at 10^6 samples (the comparison
//! with Mitsuba 3), its two phases, its throughput at 10^8 samples and the whole default gate
//! suite. Every test is the registered catalog case, run through [`chi2::run`] as
//! `mcverify chi2 --warp cosine_hemisphere` runs it, so the benchmark times the path users run.

use super::BenchError;
use crate::stats::chi2::Config;
use crate::study::{catalog, chi2};
use std::time::Instant;

/// The case every figure here is about.
pub const CASE: &str = "cosine_hemisphere";

/// Samples of the headline test (Mitsuba 3's figure is for 10^6).
pub const SAMPLES: u64 = 1_000_000;

/// Samples of the throughput test.
pub const BIG_SAMPLES: u64 = 100_000_000;

/// What `mcverify bench chi2` measured; times in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct CosineBench {
    /// Rayon worker threads.
    pub threads: usize,
    /// Cells `[nx, ny]` of the headline test.
    pub resolution: [u32; 2],
    /// The headline test, whole (fresh cell integrals, every probe), one entry per seed.
    pub whole_test: Vec<f64>,
    /// Seeds whose headline test rejected, and why (a correct warp is rejected about 1 % of the
    /// time).
    pub rejected: Vec<(u64, String)>,
    /// Sampling + binning: the case run again with its integrals cached and no probes.
    pub sampling_binning: Vec<f64>,
    /// Cell integrals: a fresh case without probes minus the cached run just after it.
    pub cell_integrals: Vec<f64>,
    /// Wall time of the [`BIG_SAMPLES`] test.
    pub big_seconds: f64,
    /// Cases of the default gate suite.
    pub suite_cases: usize,
    /// Wall time of the default gate suite.
    pub suite_seconds: f64,
    /// Whether the default gate suite passed.
    pub suite_passed: bool,
}

/// The middle run (the upper one of the two middle runs for an even count); NaN if none.
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The spec of `mcverify chi2 --warp cosine_hemisphere --no-planted` at `samples` and `seed`.
fn user_spec(samples: u64, seed: u64) -> chi2::Spec {
    chi2::Spec {
        samples,
        seed,
        alpha: 0.01,
        warps: vec![CASE.into()],
        planted: false,
        resolution: None,
        precision: Default::default(),
        cells: Default::default(),
    }
}

/// Run the benchmark with `repeat` timed runs of each 10^6-sample measurement (at least one).
pub fn cosine_bench(repeat: usize) -> Result<CosineBench, BenchError> {
    let mut out = CosineBench {
        threads: rayon::current_num_threads(),
        resolution: [0, 0],
        whole_test: Vec::new(),
        rejected: Vec::new(),
        sampling_binning: Vec::new(),
        cell_integrals: Vec::new(),
        big_seconds: 0.0,
        suite_cases: 0,
        suite_seconds: 0.0,
        suite_passed: false,
    };
    // The first run warms caches and the thread pool, as Mitsuba's numbers are for a warm kernel
    // cache; every run recomputes the cell integrals (each run builds its case afresh).
    for i in 0..repeat.max(1) as u64 + 1 {
        let t = Instant::now();
        let r = chi2::run(&user_spec(SAMPLES, i))?;
        let dt = t.elapsed().as_secs_f64();
        let o = &r.cases.first().expect("the case is registered").outcome;
        out.resolution = o.resolution;
        if i > 0 {
            out.whole_test.push(dt);
            if !o.accepted {
                out.rejected.push((i, o.reason.clone()));
            }
        }
    }
    phases(repeat.max(1), &mut out)?;
    let t = Instant::now();
    chi2::run(&user_spec(BIG_SAMPLES, 0))?;
    out.big_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let r = chi2::run(&chi2::Spec::default())?;
    out.suite_seconds = t.elapsed().as_secs_f64();
    out.suite_cases = r.cases.len();
    out.suite_passed = r.passed;
    Ok(out)
}

/// The two phases of the headline test, through the catalog case: without probes, once fresh
/// (integrals + sampling + binning) and once with the integrals it just cached.
fn phases(repeat: usize, out: &mut CosineBench) -> Result<(), BenchError> {
    let cfg = Config {
        samples: SAMPLES,
        alpha: 0.01,
        pdf_checks: 0,
        inverse_checks: 0,
        keep_points: 0,
        ..Config::default()
    };
    for _ in 0..repeat {
        let case = catalog::correct_where(|id| id == CASE)
            .into_iter()
            .find(|c| c.id == CASE)
            .expect("registered");
        let err = |source| BenchError::Chi2 {
            case: case.name.clone(),
            source,
        };
        let t = Instant::now();
        std::hint::black_box(case.run(&cfg).map_err(err)?);
        let fresh = t.elapsed().as_secs_f64();
        let t = Instant::now();
        std::hint::black_box(case.run(&cfg).map_err(err)?);
        let cached = t.elapsed().as_secs_f64();
        out.sampling_binning.push(cached);
        out.cell_integrals.push(fresh - cached);
    }
    Ok(())
}
