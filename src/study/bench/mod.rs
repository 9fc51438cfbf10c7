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
//!
//! Files, one job each: [`spec`] (the spec and its validation), [`harness`] (timing), [`machine`]
//! (`/proc` probes), [`result`] (what is measured), [`scene`] (the procedural height field), the
//! parts ([`chi2`], [`samplers`], [`convergence`], [`render`], run in order by [`run`][run-mod]),
//! [`cosine`] (`mcverify bench chi2`) and [`report`] (`bench.json`, plots, summary). The
//! `impl Kind` is here.
//!
//! [run-mod]: mod@run

pub mod chi2;
pub mod convergence;
pub mod cosine;
pub mod harness;
pub mod machine;
pub mod render;
pub mod report;
pub mod result;
pub mod run;
pub mod samplers;
pub mod scene;
pub mod spec;

pub use chi2::resolution_for;
pub use cosine::{CosineBench, cosine_bench};
pub use harness::{MAX_RUNS, Repeat, Timing};
pub use machine::{Machine, process_cpu_seconds};
pub use render::{
    BvhTime, MAX_BIG_MESH, RenderBench, RenderBenchSpec, load_scene, render_bench, render_rates,
};
pub use result::{
    BenchResult, Chi2Point, Chi2Scaling, Chi2Warp, DiscrepancyTime, PartTime, RenderRate,
    RenderScaling, SamplerRate, StudyTime, TrianglePoint,
};
pub use run::{run, run_with_progress};
pub use samplers::{PointsBench, discrepancy_times, points_bench, sampler_rates};
pub use scene::{heightfield_mesh, heightfield_scene};
pub use spec::{
    Chi2ScalingSpec, Chi2Spec, ConvergenceSpec, RenderScalingSpec, RenderSpec, SamplersSpec, Spec,
};

use crate::render::RenderError;
use crate::sampler::SamplerError;
use crate::stats::domain::DomainError;
use crate::study::{Env, Error, Kind, SpecError, Verdict, WriteOptions};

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

/// The benchmark (`kind = "bench"`): timings, written to `bench.json`, not `result.json`.
pub struct Bench;

impl Kind for Bench {
    const NAME: &'static str = "bench";
    const VOLATILE: bool = true;
    type Spec = Box<Spec>;
    type Result = BenchResult;
    fn validate(spec: &Box<Spec>) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Box<Spec>, env: &mut Env) -> Result<BenchResult, Error> {
        (env.progress)(&format!(
            "mcverify bench: {} ({} rayon threads; each time is the fastest of at least {} runs adding up to {} s)",
            spec.parts.join(", "),
            rayon::current_num_threads(),
            spec.repeats,
            spec.min_seconds
        ));
        run_with_progress(spec, &mut |line| (env.progress)(&format!("  {line}")))
            .map_err(Error::other)
    }
    fn write(
        dir: &std::path::Path,
        spec: &Box<Spec>,
        r: &BenchResult,
        _: WriteOptions,
    ) -> Result<(), Error> {
        Ok(report::write(dir, spec, r)?)
    }
    fn verdict(_: &Box<Spec>, r: &BenchResult) -> Verdict {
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
        Verdict {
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
    use crate::stats::domain::Domain;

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
