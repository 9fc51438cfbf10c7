//! The point-set study (`kind = "pointsets"`): discrepancy table, stratification proofs, spectra,
//! discrepancy convergence, net quality (t-values, exact star discrepancy), worst 2D projections,
//! and the lecture's figures, for every sampler;
//! and [`analyze`], the same measures applied to a point set from outside.
//!
//! [`run`] is pure (no printing, no files): spec in, [`PointsetsResult`] out, bit-identical for any
//! `RAYON_NUM_THREADS`. [`write_report`] turns a result into `result.json`, PNG plots and a Markdown
//! summary; plots read the result struct only. Specs are read through the registry like every
//! kind's ([`crate::study::load_kind`] for `mcverify pointsets`).
//!
//! Files, one job each: [`spec`] (fields, defaults, validation), `run` (the order of the parts),
//! `table` (discrepancies and spectra), `strata` (stratification proofs), `convergence`, `nets`
//! (t-values by counting and from Sobol's matrices, exact star discrepancy),
//! `projections`, `lecture`, `gates`, [`result`] (the result structs), `report` and `summary`
//! (the writer and its Markdown), `analyze`.
//!
//! Command line (see `mcverify <command> --help`):
//! - `mcverify pointsets [experiments/pointsets.toml] [--out reports/pointsets]`: this study; exit 1
//!   if a gate fails (a guaranteed stratification property broken, or the Halton high-pair artefact
//!   not measured);
//! - `mcverify points --sampler halton --randomize owen --n 1024 --dims 2 --seed 7 --format csv`:
//!   one point set (replicate `--replicate`), CSV (one point per line) or JSON;
//! - `mcverify discrepancy FILE --method l2-star|cd|wd|md`: the value is the last token;
//! - `mcverify analyze FILE [--out DIR]`: test your own sampler without Rust: discrepancies, the
//!   `(t, m, 2)`-net quality of dimensions 0-1, Latin / strata / Halton-box checks, the worst 2D
//!   projection, and scatter, spectrum and radial-spectrum plots of a CSV point file;
//! - `mcverify bench points [--check]`: generation throughput and discrepancy timings.

mod analyze;
mod convergence;
mod gates;
mod lecture;
mod nets;
mod projections;
mod report;
pub mod result;
mod run;
pub mod spec;
mod strata;
mod summary;
mod table;

pub use analyze::{
    ANALYZE_NET_WORK, ANALYZE_STAR_WORK, Analysis, MAX_ANALYZE_K, MAX_ANALYZE_POINTS, MeanSpectrum,
    analyze, mean_spectrum, write_analyses, write_analysis,
};
pub use report::{scatter_panels, spectrum_image, write_report};
pub use result::{
    ConvergenceRow, Gate, Lecture, LecturePanel, MeanSd, NetRow, PointsetsResult, ProjectionResult,
    SamplerResult, StratRow,
};
pub use run::run;
pub use spec::{
    ConvergenceSpec, LectureSpec, MAX_LIST, MAX_NET_M, MAX_POINTS, MAX_REPLICATES, MAX_STAR_N,
    NetsSpec, PointsetsSpec, ProjectionSpec, StratificationSpec,
};
pub use summary::summary_markdown;

use super::{Env, Error, Kind, SpecError, Verdict, WriteOptions, experiment::verdict_text};
use std::path::Path;

/// The point-set study (`kind = "pointsets"`).
pub struct Pointsets;

impl Kind for Pointsets {
    const NAME: &'static str = "pointsets";
    type Spec = Box<PointsetsSpec>;
    type Result = PointsetsResult;
    fn validate(spec: &Box<PointsetsSpec>) -> Result<(), SpecError> {
        spec.validate()
    }
    fn run(spec: &Box<PointsetsSpec>, _: &mut Env) -> Result<PointsetsResult, Error> {
        run(spec)
    }
    fn write(
        dir: &Path,
        spec: &Box<PointsetsSpec>,
        r: &PointsetsResult,
        _: WriteOptions,
    ) -> Result<(), Error> {
        write_report(dir, spec, r)?;
        Ok(())
    }
    fn verdict(_: &Box<PointsetsSpec>, r: &PointsetsResult) -> Verdict {
        let failed: Vec<&str> = r
            .gates
            .iter()
            .filter(|g| !g.pass)
            .map(|g| g.name.as_str())
            .collect();
        Verdict {
            passed: r.passed(),
            summary: format!(
                "point sets: {} gates, {}",
                r.gates.len(),
                verdict_text(failed.is_empty(), &failed, ", ")
            ),
        }
    }
}
