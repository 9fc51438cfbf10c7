//! The benchmark (`kind = "bench"`, and `mcverify bench` without a subcommand): every speed the
//! crate cares about measured side by side in one run, and how the costs scale.
//!
//! Parts (each can be switched off with `parts`):
//! - `chi2`: the chi-square test of every registered correct warp at 10^6 samples: the whole test
//!   (fresh cell integrals, every probe) and sampling + binning alone (the same test again with its
//!   cell integrals cached and no probes: the histogram plus Pearson's statistic, which is a few
//!   microseconds);
//! - `chi2_scaling`: one warp's test time against N and against the number of cells;
//! - `samplers`: values generated per second by every sampler (streaming, and into one buffer);
//! - `convergence`: wall time of the convergence gate study and, optionally, of the default study
//!   with fewer replicates;
//! - `render`: camera samples and rays per second, ao and direct, on a scene (the Cornell box);
//! - `render_scaling`: BVH build and render time against the triangle count of a procedural height
//!   field built in memory through the renderer's public types.
//!
//! Every measurement is repeated `repeats` times; the fastest run is the headline figure (other
//! load on the machine only ever adds time), the median is kept beside it. Slopes are least-squares
//! fits of `ln time` against `ln size` over the fastest runs. Timings are measured, never asserted:
//! the result is not reproducible byte for byte, so it goes to `bench.json`, not `result.json`.
//!
//! ```toml
//! kind = "bench"
//! repeats = 3
//! parts = ["chi2", "render"]
//! [chi2]
//! warps = ["cosine_*"]
//! ```

use super::{SpecError, catalog, convergence};
use crate::render::integrator::{self, Integrator, RenderOptions};
use crate::render::mesh::TriMesh;
use crate::render::samplers;
use crate::render::scene::{
    Bsdf, CameraDesc, FilmDesc, FovAxis, Geometry, SamplerDesc, SceneDesc, ShapeDesc,
};
use crate::render::world::World;
use crate::render::{RenderError, transform};
use crate::sampler::{Sampler, SamplerError, SamplerKind, points};
use crate::stats::chi2::Config;
use crate::stats::discrepancy::{Method, discrepancy};
use crate::stats::domain::{Domain, DomainError};
use crate::stats::fit::{PowerLaw, fit_power_law};
use glam::{DVec3, UVec2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The parts of the benchmark, in the order they run.
pub const PARTS: &[&str] = &[
    "chi2",
    "chi2_scaling",
    "samplers",
    "convergence",
    "render",
    "render_scaling",
];

/// Errors of the benchmark.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A spec field is invalid (names the field).
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A chi-square test could not be set up.
    #[error("chi-square test of {case}: {source}")]
    Chi2 {
        /// The case's name.
        case: String,
        /// The cause.
        source: DomainError,
    },
    /// A sampler could not be built.
    #[error(transparent)]
    Sampler(#[from] SamplerError),
    /// The scene could not be loaded or rendered.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A convergence study failed to run.
    #[error("convergence study: {0}")]
    Convergence(SpecError),
}

fn default_repeats() -> u32 {
    3
}
fn default_min_seconds() -> f64 {
    0.15
}

/// Most runs of one measurement that `min_seconds` can ask for.
pub const MAX_RUNS: u32 = 100;
fn default_parts() -> Vec<String> {
    PARTS.iter().map(|s| s.to_string()).collect()
}

/// Spec of the benchmark (`kind = "bench"`); every field has a default, and the defaults are the
/// full benchmark (`experiments/bench.toml` spells them out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Timed runs per measurement (the fastest is reported, the median kept).
    #[serde(default = "default_repeats")]
    pub repeats: u32,
    /// Short measurements are repeated beyond `repeats` until their runs add up to this many
    /// seconds (at most [`MAX_RUNS`] runs): the fastest of many runs of a few milliseconds is far
    /// steadier than the fastest of three when other work shares the machine.
    #[serde(default = "default_min_seconds")]
    pub min_seconds: f64,
    /// Which parts to run (see [`PARTS`]).
    #[serde(default = "default_parts")]
    pub parts: Vec<String>,
    /// The per-warp chi-square throughput.
    #[serde(default)]
    pub chi2: Chi2Spec,
    /// Chi-square time against N and against the number of cells.
    #[serde(default)]
    pub chi2_scaling: Chi2ScalingSpec,
    /// Sampler generation rates.
    #[serde(default)]
    pub samplers: SamplersSpec,
    /// Convergence study times.
    #[serde(default)]
    pub convergence: ConvergenceSpec,
    /// Render throughput on a scene.
    #[serde(default)]
    pub render: RenderSpec,
    /// Render and BVH build time against the triangle count.
    #[serde(default)]
    pub render_scaling: RenderScalingSpec,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            repeats: default_repeats(),
            min_seconds: default_min_seconds(),
            parts: default_parts(),
            chi2: Chi2Spec::default(),
            chi2_scaling: Chi2ScalingSpec::default(),
            samplers: SamplersSpec::default(),
            convergence: ConvergenceSpec::default(),
            render: RenderSpec::default(),
            render_scaling: RenderScalingSpec::default(),
        }
    }
}

/// `[chi2]`: the per-warp chi-square throughput.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Chi2Spec {
    /// Samples per test.
    pub samples: u64,
    /// Which correct cases: ids, names or globs (`*` = every registered correct warp, at every
    /// parameter setting).
    pub warps: Vec<String>,
}

impl Default for Chi2Spec {
    fn default() -> Self {
        Chi2Spec {
            samples: 1_000_000,
            warps: vec!["*".into()],
        }
    }
}

/// `[chi2_scaling]`: one warp's test time against N and against the number of cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Chi2ScalingSpec {
    /// The warp (id or name of one correct case without a fixed resolution).
    pub warp: String,
    /// The ladder of sample counts (at the warp's default resolution).
    pub n: Vec<u64>,
    /// The ladder of cell counts (the grid nearest each, keeping the default aspect).
    pub cells: Vec<u64>,
    /// Samples per test on the cell ladder.
    pub cells_samples: u64,
}

impl Default for Chi2ScalingSpec {
    fn default() -> Self {
        Chi2ScalingSpec {
            warp: "cosine_hemisphere".into(),
            n: vec![100_000, 1_000_000, 10_000_000, 100_000_000],
            cells: vec![100, 1_000, 10_000, 100_000],
            cells_samples: 1_000_000,
        }
    }
}

/// `[samplers]`: values generated per second by every sampler of [`SamplerKind::catalog`]
/// (except `grid`, which is `stratified` without jitter).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SamplersSpec {
    /// Values per measurement (points = values / dims).
    pub values: u64,
    /// Dimensions of the generated sets.
    pub dims: Vec<u64>,
    /// Also time writing the whole set into one buffer (adds the memory bus).
    pub materialised: bool,
}

impl Default for SamplersSpec {
    fn default() -> Self {
        SamplersSpec {
            values: 1 << 21,
            dims: vec![2, 16],
            materialised: true,
        }
    }
}

/// `[convergence]`: convergence study wall times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConvergenceSpec {
    /// Time the CI-scale gate study ([`convergence::Spec::gate`]).
    pub gate: bool,
    /// Also time the default study ([`convergence::Spec::default`]) with this many replicates
    /// instead of its 256 (absent: skip it).
    pub default_replicates: Option<u32>,
    /// Timed runs of each study (they take seconds; overrides the top-level `repeats`).
    pub repeats: u32,
}

impl Default for ConvergenceSpec {
    fn default() -> Self {
        ConvergenceSpec {
            gate: true,
            default_replicates: Some(64),
            repeats: 1,
        }
    }
}

/// `[render]`: camera samples and rays per second, ao (cosine) and direct (MIS), on a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSpec {
    /// The scene (its `$res` and `$spp` defaults are set from the fields below).
    pub scene: PathBuf,
    /// Film width and height.
    pub res: u32,
    /// Samples per pixel of each timed render.
    pub spp: u32,
}

impl Default for RenderSpec {
    fn default() -> Self {
        RenderSpec {
            scene: PathBuf::from("experiments/scenes/cornell-box/cornell_box.xml"),
            res: 256,
            spp: 16,
        }
    }
}

/// `[render_scaling]`: BVH build and ao render time against the triangle count of a procedural
/// height field ([`heightfield_mesh`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderScalingSpec {
    /// The ladder of triangle counts (each rounded to the nearest 2 n^2).
    pub triangles: Vec<u64>,
    /// Film width and height of the timed renders.
    pub res: u32,
    /// Samples per pixel of the timed renders.
    pub spp: u32,
}

impl Default for RenderScalingSpec {
    fn default() -> Self {
        RenderScalingSpec {
            triangles: vec![100, 1_000, 10_000, 100_000, 1_000_000],
            res: 128,
            spp: 8,
        }
    }
}

fn check_range(
    field: &'static str,
    v: u64,
    lo: u64,
    hi: u64,
    expected: &'static str,
) -> Result<(), SpecError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(SpecError::field(field, v, expected))
    }
}

fn check_ladder(
    field: &'static str,
    v: &[u64],
    lo: u64,
    hi: u64,
    expected: &'static str,
) -> Result<(), SpecError> {
    let mut distinct = v.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() < 2 {
        return Err(SpecError::field(field, format!("{v:?}"), expected)
            .with_hint("a slope needs at least two distinct values"));
    }
    for &x in v {
        check_range(field, x, lo, hi, expected)?;
    }
    Ok(())
}

impl Spec {
    /// Whether part `name` runs.
    pub fn runs(&self, name: &str) -> bool {
        self.parts.iter().any(|p| p == name)
    }

    /// Check the values serde cannot; errors name the field.
    pub fn validate(&self) -> Result<(), SpecError> {
        check_range(
            "repeats",
            self.repeats.into(),
            1,
            MAX_RUNS.into(),
            "in 1..=100",
        )?;
        if !(0.0..=60.0).contains(&self.min_seconds) {
            return Err(SpecError::field(
                "min_seconds",
                self.min_seconds,
                "in 0..=60 (seconds)",
            ));
        }
        if self.parts.is_empty() {
            return Err(SpecError::field("parts", "[]", "a non-empty list")
                .with_hint(format!("parts: {}", PARTS.join(", "))));
        }
        for (i, p) in self.parts.iter().enumerate() {
            if !PARTS.contains(&p.as_str()) {
                return Err(SpecError::field("parts", format!("{p:?}"), "a known part")
                    .with_hint(format!("parts: {}", PARTS.join(", "))));
            }
            if self.parts[..i].contains(p) {
                return Err(SpecError::field("parts", format!("{p:?}"), "listed once"));
            }
        }
        let c = &self.chi2;
        check_range(
            "chi2.samples",
            c.samples,
            1_000,
            1_000_000_000,
            "in 1000..=10^9",
        )?;
        if c.warps.is_empty() {
            return Err(SpecError::field(
                "chi2.warps",
                "[]",
                "a non-empty list of ids, names or globs",
            ));
        }
        let cases = catalog::correct_cases();
        for w in &c.warps {
            if !cases.iter().any(|k| catalog::matches(w, k)) {
                return Err(SpecError::field(
                    "chi2.warps",
                    format!("{w:?}"),
                    "an id, name or glob matching a registered correct warp",
                ));
            }
        }
        let s = &self.chi2_scaling;
        scaling_case(&s.warp)?;
        check_ladder(
            "chi2_scaling.n",
            &s.n,
            1_000,
            1_000_000_000,
            "a list of sample counts in 1000..=10^9",
        )?;
        check_ladder(
            "chi2_scaling.cells",
            &s.cells,
            4,
            10_000_000,
            "a list of cell counts in 4..=10^7",
        )?;
        check_range(
            "chi2_scaling.cells_samples",
            s.cells_samples,
            1_000,
            1_000_000_000,
            "in 1000..=10^9",
        )?;
        let p = &self.samplers;
        check_range(
            "samplers.values",
            p.values,
            1_024,
            points::MAX_VALUES,
            "in 1024..=2^26",
        )?;
        if p.dims.is_empty() {
            return Err(SpecError::field(
                "samplers.dims",
                "[]",
                "a non-empty list of dimensions",
            ));
        }
        for &d in &p.dims {
            check_range("samplers.dims", d, 1, 256, "dimensions in 1..=256")?;
        }
        let v = &self.convergence;
        if let Some(r) = v.default_replicates {
            check_range(
                "convergence.default_replicates",
                r.into(),
                2,
                4096,
                "in 2..=4096",
            )?;
        }
        check_range(
            "convergence.repeats",
            v.repeats.into(),
            1,
            100,
            "in 1..=100",
        )?;
        if self.runs("convergence") && !v.gate && v.default_replicates.is_none() {
            return Err(SpecError::field(
                "convergence.gate",
                "false",
                "true when the convergence part runs",
            )
            .with_hint(
                "or set convergence.default_replicates, or drop \"convergence\" from parts",
            ));
        }
        let r = &self.render;
        check_range("render.res", r.res.into(), 1, 4096, "in 1..=4096")?;
        check_range("render.spp", r.spp.into(), 1, 65_536, "in 1..=65536")?;
        crate::render::check_image_size(r.res, r.res, r.spp).map_err(|e| {
            SpecError::field("render.res", r.res, "small enough for render.spp").with_hint(e)
        })?;
        let t = &self.render_scaling;
        check_ladder(
            "render_scaling.triangles",
            &t.triangles,
            2,
            20_000_000,
            "a list of triangle counts in 2..=2 x 10^7",
        )?;
        check_range("render_scaling.res", t.res.into(), 1, 4096, "in 1..=4096")?;
        check_range(
            "render_scaling.spp",
            t.spp.into(),
            1,
            65_536,
            "in 1..=65536",
        )?;
        crate::render::check_image_size(t.res, t.res, t.spp).map_err(|e| {
            SpecError::field(
                "render_scaling.res",
                t.res,
                "small enough for render_scaling.spp",
            )
            .with_hint(e)
        })?;
        Ok(())
    }
}

/// Index in [`catalog::correct_cases`] of the scaling warp.
fn scaling_case(warp: &str) -> Result<usize, SpecError> {
    let cases = catalog::correct_cases();
    let found: Vec<usize> = cases
        .iter()
        .enumerate()
        .filter(|(_, c)| c.id == warp || c.name == warp)
        .map(|(i, _)| i)
        .collect();
    let Some(&i) = found.first() else {
        return Err(SpecError::field(
            "chi2_scaling.warp",
            format!("{warp:?}"),
            "the id or name of a registered correct warp",
        ));
    };
    if cases[i].resolution.is_some() {
        return Err(SpecError::field(
            "chi2_scaling.warp",
            format!("{warp:?}"),
            "a warp without a fixed histogram resolution",
        )
        .with_hint("its cell count cannot be varied"));
    }
    Ok(i)
}

/// Wall times of the repeated runs of one measurement, in seconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// Every run, in order.
    pub runs: Vec<f64>,
    /// The fastest run (the headline figure).
    pub best: f64,
    /// The median run.
    pub median: f64,
}

impl Timing {
    /// From the runs (at least one).
    pub fn from_runs(runs: Vec<f64>) -> Timing {
        let mut s = runs.clone();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n == 0 {
            f64::NAN
        } else if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        Timing {
            best: s.first().copied().unwrap_or(f64::NAN),
            median,
            runs,
        }
    }
}

/// How often to repeat a measurement: at least `repeats` runs, and more (up to [`MAX_RUNS`])
/// until the runs add up to `min_seconds`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Repeat {
    /// Fewest runs.
    pub repeats: u32,
    /// Least total time of the runs, in seconds.
    pub min_seconds: f64,
}

impl Repeat {
    /// Exactly `repeats` runs.
    pub fn times(repeats: u32) -> Repeat {
        Repeat {
            repeats,
            min_seconds: 0.0,
        }
    }

    fn more(&self, runs: u32, total: f64) -> bool {
        runs < self.repeats.max(1) || (total < self.min_seconds && runs < MAX_RUNS)
    }
}

impl Spec {
    fn repeat(&self) -> Repeat {
        Repeat {
            repeats: self.repeats,
            min_seconds: self.min_seconds,
        }
    }
}

/// Time `f` as often as `rep` asks; returns the timing and the last run's output.
fn measure<T, E>(rep: Repeat, mut f: impl FnMut(u32) -> Result<T, E>) -> Result<(Timing, T), E> {
    let mut runs = Vec::new();
    let mut last = None;
    while rep.more(runs.len() as u32, runs.iter().sum()) {
        let t = Instant::now();
        let out = f(runs.len() as u32)?;
        runs.push(t.elapsed().as_secs_f64());
        last = Some(std::hint::black_box(out));
    }
    Ok((Timing::from_runs(runs), last.expect("at least one run")))
}

/// CPU time of this process (user + system, all threads) from `/proc/self/stat`, in seconds
/// (Linux; clock ticks of 1/100 s, so only meaningful over tenths of a second). `None` elsewhere.
pub fn process_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn load_average() -> Option<[f64; 3]> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = s
        .split_whitespace()
        .take(3)
        .filter_map(|t| t.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

fn cpu_model() -> Option<String> {
    let s = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    s.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_string())
}

/// The machine the benchmark ran on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Machine {
    /// Rayon worker threads (`RAYON_NUM_THREADS`, else the core count).
    pub rayon_threads: usize,
    /// `std::thread::available_parallelism` (cores available to this process).
    pub available_parallelism: Option<usize>,
    /// CPU model from `/proc/cpuinfo`.
    pub cpu_model: Option<String>,
    /// 1, 5 and 15 minute load averages when the benchmark started (other load slows it).
    pub load_average_start: Option<[f64; 3]>,
    /// The load averages when it ended.
    pub load_average_end: Option<[f64; 3]>,
}

/// Wall and CPU time of one part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartTime {
    /// Part name (one of [`PARTS`]).
    pub part: String,
    /// Wall time in seconds.
    pub seconds: f64,
    /// CPU seconds of the process over the part (all threads); CPU / wall near the thread count
    /// means the part kept every core busy.
    pub cpu_seconds: Option<f64>,
}

/// Chi-square throughput of one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chi2Warp {
    /// Warp id.
    pub id: String,
    /// Case name with parameters.
    pub name: String,
    /// Histogram domain: `line`, `plane` or `sphere`.
    pub domain: String,
    /// Cells `[nx, ny]`.
    pub resolution: [u32; 2],
    /// Samples per test.
    pub samples: u64,
    /// The whole test, cell integrals computed afresh.
    pub whole_test: Timing,
    /// Sampling + binning: the test with cached integrals and no probes.
    pub sampling_binning: Timing,
    /// `samples / whole_test.best`.
    pub whole_test_samples_per_s: f64,
    /// `samples / sampling_binning.best`.
    pub sampling_binning_samples_per_s: f64,
    /// Whether the last whole test accepted (a correct warp is rejected about 1 % of the time).
    pub accepted: bool,
}

/// One point of a chi-square scaling ladder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chi2Point {
    /// Samples.
    pub samples: u64,
    /// Cells (`nx * ny`).
    pub cells: u64,
    /// Cells `[nx, ny]`.
    pub resolution: [u32; 2],
    /// The whole test, integrals afresh.
    pub whole_test: Timing,
    /// Sampling + binning (integrals cached, no probes).
    pub sampling_binning: Timing,
}

/// Chi-square time against N and against the number of cells, with fitted log-log slopes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chi2Scaling {
    /// Case name.
    pub warp: String,
    /// The N ladder at the default resolution.
    pub vs_samples: Vec<Chi2Point>,
    /// The cell ladder at `cells_samples`.
    pub vs_cells: Vec<Chi2Point>,
    /// Fit of the whole test's time against N.
    pub whole_test_vs_samples: Option<PowerLaw>,
    /// Fit of sampling + binning time against N.
    pub sampling_binning_vs_samples: Option<PowerLaw>,
    /// Fit of the whole test's time against cells.
    pub whole_test_vs_cells: Option<PowerLaw>,
    /// Fit of sampling + binning time against cells.
    pub sampling_binning_vs_cells: Option<PowerLaw>,
}

/// Generation rate of one sampler at one dimension count.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SamplerRate {
    /// Sampler id.
    pub sampler: String,
    /// Dimensions.
    pub dims: u64,
    /// Values generated per run (points x dims).
    pub values: u64,
    /// Streaming: each task fills a reused chunk buffer and sums it, as an integration study does.
    pub streaming: Timing,
    /// `values / streaming.best`.
    pub values_per_second: f64,
    /// The whole set written into one buffer.
    pub materialised: Option<Timing>,
    /// `values / materialised.best`.
    pub materialised_values_per_second: Option<f64>,
}

/// Time of one discrepancy computation (O(n^2 d)).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiscrepancyTime {
    /// Points.
    pub n: u64,
    /// Dimensions.
    pub dims: u64,
    /// Method name.
    pub method: String,
    /// Wall times.
    pub time: Timing,
}

/// Wall time of a convergence study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyTime {
    /// `gate` or `default`.
    pub study: String,
    /// Replicates per (sampler, integrand, N).
    pub replicates: u32,
    /// Fitted series.
    pub series: usize,
    /// (sampler, integrand, N) records.
    pub records: usize,
    /// Wall times.
    pub time: Timing,
    /// Whether the study's checks passed (not part of the benchmark's verdict).
    pub passed: bool,
    /// Its failures, if any.
    pub failures: Vec<String>,
}

/// Throughput of one integrator on one scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderRate {
    /// Scene file (or a description of a procedural one).
    pub scene: String,
    /// Integrator label.
    pub integrator: String,
    /// Film width.
    pub width: u32,
    /// Film height.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Wall times of the renders.
    pub time: Timing,
    /// Camera samples per render.
    pub camera_samples: u64,
    /// Rays per render (camera, shadow and bounce rays).
    pub rays: u64,
    /// `camera_samples / time.best`.
    pub camera_samples_per_s: f64,
    /// `rays / time.best`.
    pub rays_per_s: f64,
    /// CPU seconds (all threads) of the fastest render (1/100 s resolution).
    pub cpu_seconds: Option<f64>,
    /// Camera samples per CPU second; robust to other load on the machine.
    pub camera_samples_per_cpu_s: Option<f64>,
}

/// One point of the triangle ladder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrianglePoint {
    /// Triangles in the mesh.
    pub triangles: u64,
    /// `World::new`: flattening the scene and building the BVH.
    pub world_build: Timing,
    /// The BVH build alone (as the world measures it).
    pub bvh_build: Timing,
    /// The ao render.
    pub render: Timing,
    /// Rays per render.
    pub rays: u64,
    /// `rays / render.best`.
    pub rays_per_s: f64,
}

/// BVH build and render time against the triangle count, with fitted log-log slopes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderScaling {
    /// Integrator label.
    pub integrator: String,
    /// Film width and height.
    pub res: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// The ladder.
    pub points: Vec<TrianglePoint>,
    /// Fit of the BVH build time.
    pub bvh_build_vs_triangles: Option<PowerLaw>,
    /// Fit of the world build time.
    pub world_build_vs_triangles: Option<PowerLaw>,
    /// Fit of the render time.
    pub render_vs_triangles: Option<PowerLaw>,
}

/// Everything one benchmark run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchResult {
    /// The machine.
    pub machine: Machine,
    /// Start time, seconds since the Unix epoch.
    pub started_unix_seconds: f64,
    /// Wall time of the whole run.
    pub total_seconds: f64,
    /// Wall and CPU time per part.
    pub parts: Vec<PartTime>,
    /// Per-warp chi-square throughput.
    pub chi2: Option<Vec<Chi2Warp>>,
    /// Chi-square scaling.
    pub chi2_scaling: Option<Chi2Scaling>,
    /// Sampler generation rates.
    pub samplers: Option<Vec<SamplerRate>>,
    /// Convergence study times.
    pub convergence: Option<Vec<StudyTime>>,
    /// Render throughput.
    pub render: Option<Vec<RenderRate>>,
    /// Render scaling.
    pub render_scaling: Option<RenderScaling>,
}

fn domain_name(d: &Domain) -> &'static str {
    match d {
        Domain::Line { .. } => "line",
        Domain::Plane { .. } => "plane",
        Domain::Sphere => "sphere",
    }
}

/// The grid nearest `cells` cells on `domain` with the default aspect (sphere: 2 phi cells per z
/// cell; plane: square; line: `cells` x 1).
pub fn resolution_for(domain: &Domain, cells: u64) -> [u32; 2] {
    let c = cells.max(1) as f64;
    let side = |v: f64| (v.round() as u32).clamp(1, 4096);
    match domain {
        Domain::Line { .. } => [side(c), 1],
        Domain::Plane { .. } => [side(c.sqrt()); 2],
        Domain::Sphere => {
            let ny = side((c / 2.0).sqrt());
            [side(c / ny as f64), ny]
        }
    }
}

/// Whole test (fresh integrals) and sampling + binning (cached integrals, no probes) of the
/// `index`-th correct case, in pairs as often as `rep` asks (of the faster of the two); a fresh
/// case per pair so every whole test integrates its cells.
fn time_case(
    index: usize,
    cfg: &Config,
    rep: Repeat,
) -> Result<(Timing, Timing, crate::stats::chi2::Outcome), BenchError> {
    let warm_cfg = Config {
        pdf_checks: 0,
        inverse_checks: 0,
        keep_points: 0,
        ..cfg.clone()
    };
    let (mut cold, mut warm) = (Vec::new(), Vec::new());
    let mut last = None;
    let mut r = 0u32;
    while rep.more(r, cold.iter().sum::<f64>().min(warm.iter().sum())) {
        r += 1;
        let case = catalog::correct_cases().swap_remove(index);
        let err = |source| BenchError::Chi2 {
            case: case.name.clone(),
            source,
        };
        let c = Config {
            seed: r as u64,
            ..cfg.clone()
        };
        let t = Instant::now();
        let o = case.run(&c).map_err(err)?;
        cold.push(t.elapsed().as_secs_f64());
        let w = Config {
            seed: r as u64,
            ..warm_cfg.clone()
        };
        let t = Instant::now();
        let o2 = case.run(&w).map_err(err)?;
        warm.push(t.elapsed().as_secs_f64());
        std::hint::black_box(o2);
        last = Some(o);
    }
    Ok((
        Timing::from_runs(cold),
        Timing::from_runs(warm),
        last.expect("at least one run"),
    ))
}

fn chi2_part(spec: &Spec, progress: &mut dyn FnMut(&str)) -> Result<Vec<Chi2Warp>, BenchError> {
    let cfg = Config {
        samples: spec.chi2.samples,
        ..Config::default()
    };
    let cases = catalog::correct_cases();
    let mut out = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        if !spec.chi2.warps.iter().any(|w| catalog::matches(w, case)) {
            continue;
        }
        let (whole, sb, o) = time_case(i, &cfg, spec.repeat())?;
        let n = cfg.samples as f64;
        let row = Chi2Warp {
            id: case.id.to_string(),
            name: case.name.clone(),
            domain: domain_name(&o.domain).into(),
            resolution: o.resolution,
            samples: cfg.samples,
            whole_test_samples_per_s: n / whole.best,
            sampling_binning_samples_per_s: n / sb.best,
            whole_test: whole,
            sampling_binning: sb,
            accepted: o.accepted,
        };
        progress(&format!(
            "chi2 {:<44} whole {:>8.2} ms  sampling+binning {:>8.2} ms  {:>7.1} M samples/s",
            row.name,
            row.whole_test.best * 1e3,
            row.sampling_binning.best * 1e3,
            row.sampling_binning_samples_per_s / 1e6
        ));
        out.push(row);
    }
    Ok(out)
}

fn fit(
    points: &[Chi2Point],
    x: impl Fn(&Chi2Point) -> f64,
    y: impl Fn(&Chi2Point) -> f64,
) -> Option<PowerLaw> {
    fit_power_law(&points.iter().map(|p| (x(p), y(p))).collect::<Vec<_>>())
}

fn chi2_scaling_part(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<Chi2Scaling, BenchError> {
    let s = &spec.chi2_scaling;
    let index = scaling_case(&s.warp)?;
    let name = catalog::correct_cases().swap_remove(index).name;
    let point = |samples: u64, resolution: Option<[u32; 2]>, p: &mut dyn FnMut(&str)| {
        let cfg = Config {
            samples,
            resolution,
            ..Config::default()
        };
        let (whole, sb, o) = time_case(index, &cfg, spec.repeat())?;
        p(&format!(
            "chi2 scaling {name}: N = {samples:>10}, {:>4} x {:<4} cells: whole {:>9.2} ms  sampling+binning {:>9.2} ms",
            o.resolution[0],
            o.resolution[1],
            whole.best * 1e3,
            sb.best * 1e3
        ));
        Ok::<_, BenchError>(Chi2Point {
            samples,
            cells: o.resolution[0] as u64 * o.resolution[1] as u64,
            resolution: o.resolution,
            whole_test: whole,
            sampling_binning: sb,
        })
    };
    // The case's domain, for the cell ladder's grids.
    let domain = catalog::correct_cases()
        .swap_remove(index)
        .run(&Config {
            samples: 1000,
            ..Config::default()
        })
        .map_err(|source| BenchError::Chi2 {
            case: name.clone(),
            source,
        })?
        .domain;
    let mut ns = s.n.clone();
    ns.sort_unstable();
    ns.dedup();
    let mut vs_samples = Vec::new();
    for &n in &ns {
        vs_samples.push(point(n, None, progress)?);
    }
    let mut cells = s.cells.clone();
    cells.sort_unstable();
    cells.dedup();
    let mut vs_cells: Vec<Chi2Point> = Vec::new();
    for &c in &cells {
        let res = resolution_for(&domain, c);
        if vs_cells.iter().any(|p| p.resolution == res) {
            continue;
        }
        vs_cells.push(point(s.cells_samples, Some(res), progress)?);
    }
    let n = |p: &Chi2Point| p.samples as f64;
    let c = |p: &Chi2Point| p.cells as f64;
    let whole = |p: &Chi2Point| p.whole_test.best;
    let sb = |p: &Chi2Point| p.sampling_binning.best;
    Ok(Chi2Scaling {
        warp: name,
        whole_test_vs_samples: fit(&vs_samples, n, whole),
        sampling_binning_vs_samples: fit(&vs_samples, n, sb),
        whole_test_vs_cells: fit(&vs_cells, c, whole),
        sampling_binning_vs_cells: fit(&vs_cells, c, sb),
        vs_samples,
        vs_cells,
    })
}

/// Generation rates of every sampler of [`SamplerKind::catalog`] but `grid` at each of `dims`
/// (dimension counts a sampler does not support are skipped), `values` values per run.
/// Stratified and CMJ sets are rounded down to a square number of points.
pub fn sampler_rates(
    values: u64,
    dims: &[u64],
    rep: Repeat,
    materialised: bool,
    progress: &mut dyn FnMut(&SamplerRate),
) -> Result<Vec<SamplerRate>, SamplerError> {
    let mut kinds = SamplerKind::catalog();
    kinds.retain(|k| !matches!(k, SamplerKind::Grid { .. }));
    let mut rows = Vec::new();
    for kind in &kinds {
        for &d in dims {
            if kind.validate_dims(d).is_err() {
                continue;
            }
            let mut n = (values / d).max(1);
            if matches!(
                kind,
                SamplerKind::Stratified { .. } | SamplerKind::Cmj { .. }
            ) {
                let s = n.isqrt();
                n = s * s;
            }
            let sampler = kind.build(n, 1)?;
            let chunk = points::CHUNK_POINTS * d as usize;
            let chunks = (n as usize * d as usize).div_ceil(chunk);
            // Streaming: each task fills a reused chunk buffer and consumes it (a sum), as an
            // integration study does; this measures generation, not the memory bus.
            let (streaming, _) = measure(rep, |_| {
                let sums: Vec<f64> = (0..chunks)
                    .into_par_iter()
                    .map_init(
                        || (sampler.clone(), vec![0.0; chunk]),
                        |(s, buf), c| {
                            let first = c * points::CHUNK_POINTS;
                            let len = ((n as usize - first).min(points::CHUNK_POINTS)) * d as usize;
                            s.fill(UVec2::ZERO, first as u32, d as u32, &mut buf[..len]);
                            buf[..len].iter().sum::<f64>()
                        },
                    )
                    .collect();
                Ok::<_, SamplerError>(sums)
            })?;
            // Materialised: the whole set written to one buffer (adds the memory bus).
            let mem = if materialised {
                let mut out = vec![0.0; (n * d) as usize];
                let (t, _) = measure(rep, |_| {
                    out.par_chunks_mut(chunk).enumerate().for_each_init(
                        || sampler.clone(),
                        |s, (c, o)| {
                            s.fill(UVec2::ZERO, (c * points::CHUNK_POINTS) as u32, d as u32, o)
                        },
                    );
                    Ok::<_, SamplerError>(())
                })?;
                std::hint::black_box(&out);
                Some(t)
            } else {
                None
            };
            let v = (n * d) as f64;
            let row = SamplerRate {
                sampler: kind.id(),
                dims: d,
                values: n * d,
                values_per_second: v / streaming.best,
                streaming,
                materialised_values_per_second: mem.as_ref().map(|t| v / t.best),
                materialised: mem,
            };
            progress(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Discrepancy timings (L2-star and centred) of independent points at a few (n, d): the cost of
/// the O(n^2 d) point-set analysis.
pub fn discrepancy_times(
    sizes: &[(u64, u64)],
    repeats: u32,
) -> Result<Vec<DiscrepancyTime>, SamplerError> {
    let mut out = Vec::new();
    for &(n, d) in sizes {
        let ps = points::points(&SamplerKind::Independent, n, d, 3, 0)?;
        for m in [Method::L2Star, Method::Centered] {
            let reps = if n > 8192 { 1 } else { repeats };
            let (time, _) = measure(Repeat::times(reps), |_| {
                Ok::<_, SamplerError>(discrepancy(&ps, m))
            })?;
            out.push(DiscrepancyTime {
                n,
                dims: d,
                method: m.name().into(),
                time,
            });
        }
    }
    Ok(out)
}

/// Load `scene` with its `$res` and `$spp` defaults set.
pub fn load_scene(scene: &Path, res: u32, spp: u32) -> Result<SceneDesc, RenderError> {
    let defines = vec![
        ("res".to_string(), res.to_string()),
        ("spp".to_string(), spp.to_string()),
    ];
    SceneDesc::load(scene, &defines)
}

/// Throughput of ao (cosine) and, when the scene has an emitter, direct (MIS, power heuristic)
/// on `world` at `spp`, the fastest of the renders `rep` asks for after one warm-up render at
/// 1 spp.
pub fn render_rates(
    world: &World,
    scene: &str,
    spp: u32,
    rep: Repeat,
) -> Result<Vec<RenderRate>, RenderError> {
    let mut out = Vec::new();
    for integ in [
        Integrator::from_names("ao", Some("cosine"), f64::INFINITY),
        Integrator::from_names("direct", Some("mis"), 0.0),
    ] {
        let integ = integ.map_err(RenderError::Invalid)?;
        if matches!(integ, Integrator::Direct { .. }) && world.emitters.is_empty() {
            continue;
        }
        let sampler = samplers::build("independent", spp, 1).map_err(RenderError::Invalid)?;
        let warm = samplers::build("independent", 1, 0).map_err(RenderError::Invalid)?;
        integrator::render(world, &integ, &warm, &RenderOptions::default());
        let (mut runs, mut best) = (Vec::new(), None::<(f64, u64, u64, Option<f64>)>);
        while rep.more(runs.len() as u32, runs.iter().sum()) {
            let c0 = process_cpu_seconds();
            let st = integrator::render(world, &integ, &sampler, &RenderOptions::default()).stats;
            let cpu = process_cpu_seconds().zip(c0).map(|(a, b)| a - b);
            runs.push(st.seconds);
            if best.is_none_or(|b| st.seconds < b.0) {
                best = Some((st.seconds, st.camera_samples, st.rays, cpu));
            }
        }
        let (secs, cs, rays, cpu) = best.expect("at least one run");
        out.push(RenderRate {
            scene: scene.to_string(),
            integrator: integ.label(),
            width: world.camera.width,
            height: world.camera.height,
            spp,
            time: Timing::from_runs(runs),
            camera_samples: cs,
            rays,
            camera_samples_per_s: cs as f64 / secs,
            rays_per_s: rays as f64 / secs,
            cpu_seconds: cpu,
            camera_samples_per_cpu_s: cpu.filter(|c| *c > 0.0).map(|c| cs as f64 / c),
        });
    }
    Ok(out)
}

/// A height field over [-1, 1]^2 of about `triangles` triangles (`2 n^2` for the nearest `n`):
/// smooth bumps, `z = 0.15 sin(5x) cos(4y) + 0.05 sin(13x + 7y)`, the same surface at every
/// tessellation, so only the triangle count changes between sizes. Front side +z, flat shading.
pub fn heightfield_mesh(triangles: u64) -> TriMesh {
    let n = ((triangles as f64 / 2.0).sqrt().round() as usize).max(1);
    let h = |x: f64, y: f64| {
        0.15 * (5.0 * x).sin() * (4.0 * y).cos() + 0.05 * (13.0 * x + 7.0 * y).sin()
    };
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (
                -1.0 + 2.0 * i as f64 / n as f64,
                -1.0 + 2.0 * j as f64 / n as f64,
            );
            positions.push(DVec3::new(x, y, h(x, y)));
        }
    }
    let mut tris = Vec::with_capacity(2 * n * n);
    let row = (n + 1) as u32;
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let a = j * row + i;
            let (b, c, d) = (a + 1, a + row + 1, a + row);
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    TriMesh {
        positions,
        normals: Vec::new(),
        triangles: tris,
        dropped_degenerate: 0,
    }
}

/// A scene of `mesh` (grey diffuse) under a white constant environment, seen from above at an
/// angle that fills the `res` x `res` film with the height field of [`heightfield_mesh`].
pub fn heightfield_scene(mesh: TriMesh, res: u32, spp: u32) -> SceneDesc {
    let to_world = transform::look_at(
        DVec3::new(0.0, -0.6, 2.0),
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, 1.0),
    )
    .expect("a valid look-at");
    SceneDesc {
        file: PathBuf::from("<procedural height field>"),
        camera: CameraDesc {
            to_world,
            fov_deg: 40.0,
            fov_axis: FovAxis::X,
            near_clip: 1e-3,
            far_clip: 1e4,
        },
        film: FilmDesc {
            width: res,
            height: res,
        },
        sampler: SamplerDesc {
            kind: "independent".into(),
            sample_count: spp,
            seed: None,
        },
        shapes: vec![ShapeDesc {
            geometry: Geometry::Mesh(mesh),
            bsdf: Bsdf {
                front: DVec3::splat(0.5),
                back: None,
            },
            emitter: None,
            line: 0,
        }],
        environment: Some(DVec3::ONE),
    }
}

fn render_scaling_part(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<RenderScaling, BenchError> {
    let s = &spec.render_scaling;
    let integ = Integrator::from_names("ao", Some("cosine"), f64::INFINITY)
        .map_err(RenderError::Invalid)?;
    let sampler = samplers::build("independent", s.spp, 1).map_err(RenderError::Invalid)?;
    let mut ladder = s.triangles.clone();
    ladder.sort_unstable();
    ladder.dedup();
    let mut points: Vec<TrianglePoint> = Vec::new();
    for &t in &ladder {
        let mut mesh = heightfield_mesh(t);
        mesh.validate().map_err(RenderError::Invalid)?;
        let triangles = mesh.triangles.len() as u64;
        if points.iter().any(|p| p.triangles == triangles) {
            continue;
        }
        let desc = heightfield_scene(mesh, s.res, s.spp);
        let mut world: Option<World> = None;
        let mut bvh = Vec::new();
        let (world_build, ()) = measure(spec.repeat(), |_| {
            drop(world.take());
            let w = World::new(&desc);
            bvh.push(w.bvh_build_time.as_secs_f64());
            world = Some(w);
            Ok::<_, BenchError>(())
        })?;
        drop(desc);
        let world = world.expect("built at least once");
        let warm = samplers::build("independent", 1, 0).map_err(RenderError::Invalid)?;
        integrator::render(&world, &integ, &warm, &RenderOptions::default());
        let mut rays = 0;
        let (render, ()) = measure(spec.repeat(), |_| {
            let st = integrator::render(&world, &integ, &sampler, &RenderOptions::default()).stats;
            rays = st.rays;
            Ok::<_, BenchError>(())
        })?;
        let p = TrianglePoint {
            triangles,
            world_build,
            bvh_build: Timing::from_runs(bvh),
            rays_per_s: rays as f64 / render.best,
            render,
            rays,
        };
        progress(&format!(
            "render scaling: {:>9} triangles: world {:>9.2} ms (BVH {:>9.2} ms), render {:>8.2} ms = {:>6.2} M rays/s",
            p.triangles,
            p.world_build.best * 1e3,
            p.bvh_build.best * 1e3,
            p.render.best * 1e3,
            p.rays_per_s / 1e6
        ));
        points.push(p);
    }
    let f = |y: &dyn Fn(&TrianglePoint) -> f64| {
        fit_power_law(
            &points
                .iter()
                .map(|p| (p.triangles as f64, y(p)))
                .collect::<Vec<_>>(),
        )
    };
    Ok(RenderScaling {
        integrator: integ.label(),
        res: s.res,
        spp: s.spp,
        bvh_build_vs_triangles: f(&|p| p.bvh_build.best),
        world_build_vs_triangles: f(&|p| p.world_build.best),
        render_vs_triangles: f(&|p| p.render.best),
        points,
    })
}

fn convergence_part(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<StudyTime>, BenchError> {
    let c = &spec.convergence;
    let mut studies = Vec::new();
    if c.gate {
        studies.push(("gate", convergence::Spec::gate()));
    }
    if let Some(r) = c.default_replicates {
        studies.push((
            "default",
            convergence::Spec {
                replicates: r,
                ..convergence::Spec::default()
            },
        ));
    }
    let mut out = Vec::new();
    for (name, s) in studies {
        let (time, r) = measure(Repeat::times(c.repeats), |_| convergence::run(&s))
            .map_err(BenchError::Convergence)?;
        progress(&format!(
            "convergence {name} study ({} replicates, {} series): {:.2} s{}",
            s.replicates,
            r.series.len(),
            time.best,
            if r.passed { "" } else { " (its checks failed)" }
        ));
        out.push(StudyTime {
            study: name.into(),
            replicates: s.replicates,
            series: r.series.len(),
            records: r.records.len(),
            time,
            passed: r.passed,
            failures: r.failures.clone(),
        });
    }
    Ok(out)
}

/// Run the benchmark without progress reports.
pub fn run(spec: &Spec) -> Result<BenchResult, BenchError> {
    run_with_progress(spec, &mut |_| {})
}

/// Run the benchmark; `progress` receives one line per finished measurement (the library never
/// prints).
pub fn run_with_progress(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<BenchResult, BenchError> {
    spec.validate()?;
    let started = std::time::SystemTime::now();
    let t0 = Instant::now();
    let load_average_start = load_average();
    let mut res = BenchResult {
        machine: Machine {
            rayon_threads: rayon::current_num_threads(),
            available_parallelism: std::thread::available_parallelism().ok().map(|n| n.get()),
            cpu_model: cpu_model(),
            load_average_start,
            load_average_end: None,
        },
        started_unix_seconds: started
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0),
        total_seconds: 0.0,
        parts: Vec::new(),
        chi2: None,
        chi2_scaling: None,
        samplers: None,
        convergence: None,
        render: None,
        render_scaling: None,
    };
    // Warm the thread pool and the caches once before anything is timed.
    if let Some(c) = catalog::correct_cases().first() {
        let _ = c.run(&Config {
            samples: 100_000,
            ..Config::default()
        });
    }
    for &part in PARTS {
        if !spec.runs(part) {
            continue;
        }
        let (w0, c0) = (Instant::now(), process_cpu_seconds());
        match part {
            "chi2" => res.chi2 = Some(chi2_part(spec, progress)?),
            "chi2_scaling" => res.chi2_scaling = Some(chi2_scaling_part(spec, progress)?),
            "samplers" => {
                let p = &spec.samplers;
                let rows =
                    sampler_rates(p.values, &p.dims, spec.repeat(), p.materialised, &mut |r| {
                        progress(&format!(
                            "sampler {:<16} {:>3}D: {:>9.3e} values/s{}",
                            r.sampler,
                            r.dims,
                            r.values_per_second,
                            r.materialised_values_per_second
                                .map_or(String::new(), |m| format!(" ({m:.3e} into memory)"))
                        ))
                    })?;
                res.samplers = Some(rows);
            }
            "convergence" => res.convergence = Some(convergence_part(spec, progress)?),
            "render" => {
                let r = &spec.render;
                let desc = load_scene(&r.scene, r.res, r.spp)?;
                let world = World::new(&desc);
                let rows =
                    render_rates(&world, &r.scene.display().to_string(), r.spp, spec.repeat())?;
                for l in &rows {
                    progress(&format!(
                        "render {} {}x{} {} spp: {:.3} s = {:.2} M camera samples/s, {:.2} M rays/s",
                        l.integrator,
                        l.width,
                        l.height,
                        l.spp,
                        l.time.best,
                        l.camera_samples_per_s / 1e6,
                        l.rays_per_s / 1e6
                    ));
                }
                res.render = Some(rows);
            }
            "render_scaling" => res.render_scaling = Some(render_scaling_part(spec, progress)?),
            _ => unreachable!("PARTS are matched above"),
        }
        res.parts.push(PartTime {
            part: part.into(),
            seconds: w0.elapsed().as_secs_f64(),
            cpu_seconds: process_cpu_seconds().zip(c0).map(|(a, b)| a - b),
        });
    }
    res.machine.load_average_end = load_average();
    res.total_seconds = t0.elapsed().as_secs_f64();
    Ok(res)
}

/// The benchmark (`kind = "bench"`): timings, written to `bench.json`, not `result.json`.
pub struct Bench;

impl super::Kind for Bench {
    const NAME: &'static str = "bench";
    type Spec = Box<Spec>;
    type Result = BenchResult;
    fn seed(_: &Box<Spec>) -> u64 {
        0
    }
    fn validate(spec: &Box<Spec>) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Box<Spec>, env: &mut super::Env) -> Result<BenchResult, super::Error> {
        (env.progress)(&format!(
            "mcverify bench: {} ({} rayon threads; each time is the fastest of at least {} runs adding up to {} s)",
            spec.parts.join(", "),
            rayon::current_num_threads(),
            spec.repeats,
            spec.min_seconds
        ));
        run_with_progress(spec, &mut |line| (env.progress)(&format!("  {line}")))
            .map_err(super::Error::other)
    }
    fn write(
        dir: &std::path::Path,
        spec: &Box<Spec>,
        r: &BenchResult,
        _: super::WriteOptions,
    ) -> Result<(), super::Error> {
        Ok(crate::report::bench::write(dir, spec, r)?)
    }
    fn verdict(_: &Box<Spec>, r: &BenchResult) -> super::Verdict {
        let mut parts = Vec::new();
        if let Some(rows) = &r.chi2
            && let Some(w) = rows.iter().find(|w| w.id == "cosine_hemisphere")
        {
            parts.push(format!(
                "cosine_hemisphere 10^{:.0}: {:.2} ms whole, {:.0} M samples/s sampling+binning",
                (w.samples as f64).log10(),
                w.whole_test.best * 1e3,
                w.sampling_binning_samples_per_s / 1e6
            ));
        }
        let sl = |f: &Option<crate::stats::fit::PowerLaw>| {
            f.map_or("-".to_string(), |f| format!("{:.2}", f.slope))
        };
        if let Some(c) = &r.chi2_scaling {
            parts.push(format!(
                "chi2 slope vs N {}, vs cells {}",
                sl(&c.whole_test_vs_samples),
                sl(&c.whole_test_vs_cells)
            ));
        }
        if let Some(t) = &r.render_scaling {
            parts.push(format!(
                "render slope vs triangles {}, BVH build slope {}",
                sl(&t.render_vs_triangles),
                sl(&t.bvh_build_vs_triangles)
            ));
        }
        if let Some(rows) = &r.render {
            for l in rows {
                parts.push(format!(
                    "{} {:.2} M camera samples/s",
                    l.integrator,
                    l.camera_samples_per_s / 1e6
                ));
            }
        }
        super::Verdict {
            passed: true,
            summary: format!(
                "bench in {:.1} s: {}",
                r.total_seconds,
                if parts.is_empty() {
                    "done".to_string()
                } else {
                    parts.join("; ")
                }
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_spec_is_valid_and_bad_values_name_their_field() {
        Spec::default().validate().unwrap();
        let bad = |f: fn(&mut Spec), field: &str| {
            let mut s = Spec::default();
            f(&mut s);
            let e = s.validate().unwrap_err();
            assert!(
                matches!(&e, SpecError::Field { field: got, .. } if *got == field),
                "{field}: {e}"
            );
        };
        bad(|s| s.repeats = 0, "repeats");
        bad(|s| s.min_seconds = f64::NAN, "min_seconds");
        bad(|s| s.min_seconds = -1.0, "min_seconds");
        bad(|s| s.parts = vec!["chi3".into()], "parts");
        bad(|s| s.parts = vec![], "parts");
        bad(|s| s.parts = vec!["chi2".into(), "chi2".into()], "parts");
        bad(|s| s.chi2.samples = 0, "chi2.samples");
        bad(|s| s.chi2.warps = vec!["no_such_warp".into()], "chi2.warps");
        bad(|s| s.chi2_scaling.warp = "nope".into(), "chi2_scaling.warp");
        bad(|s| s.chi2_scaling.n = vec![1_000_000], "chi2_scaling.n");
        bad(|s| s.chi2_scaling.n = vec![0, 1000], "chi2_scaling.n");
        bad(
            |s| s.chi2_scaling.cells = vec![100, 1 << 40],
            "chi2_scaling.cells",
        );
        bad(|s| s.samplers.values = 0, "samplers.values");
        bad(|s| s.samplers.dims = vec![0], "samplers.dims");
        bad(
            |s| s.convergence.default_replicates = Some(0),
            "convergence.default_replicates",
        );
        bad(|s| s.render.spp = 0, "render.spp");
        bad(
            |s| s.render_scaling.triangles = vec![1, 1_000_000_000_000],
            "render_scaling.triangles",
        );
        bad(|s| s.render_scaling.res = 0, "render_scaling.res");
    }

    #[test]
    fn a_lobe_with_a_fixed_resolution_cannot_scale_in_cells() {
        let fixed = catalog::correct_cases()
            .into_iter()
            .find(|c| c.resolution.is_some())
            .expect("the lobes fix their resolution");
        let e = scaling_case(&fixed.name).unwrap_err();
        assert!(e.to_string().contains("fixed histogram resolution"), "{e}");
    }

    #[test]
    fn resolutions_keep_the_default_aspect() {
        assert_eq!(resolution_for(&Domain::Sphere, 5050), [101, 50]);
        assert_eq!(resolution_for(&Domain::Sphere, 100), [14, 7]);
        let plane = Domain::Plane {
            min: glam::DVec2::ZERO,
            max: glam::DVec2::ONE,
        };
        assert_eq!(resolution_for(&plane, 10_000), [100, 100]);
        assert_eq!(
            resolution_for(&Domain::Line { min: 0.0, max: 1.0 }, 64),
            [64, 1]
        );
    }

    #[test]
    fn the_height_field_has_the_asked_size_and_faces_up() {
        for t in [2u64, 100, 10_000] {
            let mut m = heightfield_mesh(t);
            m.validate().unwrap();
            let got = m.triangles.len() as f64;
            assert!((got / t as f64 - 1.0).abs() < 0.25, "{t}: {got}");
            let [a, b, c] = m.triangles[0].map(|i| m.positions[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0);
        }
        assert_eq!(heightfield_mesh(1_000_000).triangles.len(), 2 * 707 * 707);
    }

    #[test]
    fn median_and_best() {
        let t = Timing::from_runs(vec![3.0, 1.0, 2.0, 10.0]);
        assert_eq!((t.best, t.median), (1.0, 2.5));
        assert_eq!(Timing::from_runs(vec![2.0]).median, 2.0);
    }
}
