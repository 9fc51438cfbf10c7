//! What one benchmark run measured: the result structs of every part, serialised into
//! `bench.json` (their field names are its keys).

use super::harness::Timing;
use super::machine::Machine;
use crate::stats::fit::PowerLaw;
use serde::Serialize;

/// Wall and CPU time of one part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartTime {
    /// Part name (one of [`super::PARTS`]).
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
