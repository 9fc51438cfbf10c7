//! `analyze`: test a point set from outside (a CSV file from any sampler) with the study's
//! measures: every discrepancy, the `(t, m, 2)`-net quality of dimensions 0-1, Latin / strata /
//! Halton-box checks, the worst 2D projection, and the spectrum of dimensions 0-1.
//!
//! [`analyze`] is pure; [`write_analysis`] writes `analysis.json` and the scatter, spectrum and
//! radial-spectrum plots.

use crate::output::plot::{LinePlot, Series, SeriesStyle};
use crate::output::{self, OutputError};
use crate::sampler::PointSet;
use crate::stats::discrepancy::{Method, discrepancy};
use crate::stats::projection::{self, PairDiscrepancy};
use crate::stats::spectrum::{self, Spectrum};
use crate::stats::stratification::{self, BoxCheck};
use crate::study::SpecError;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Most points [`analyze`] takes: its discrepancies are O(n^2).
pub const MAX_ANALYZE_POINTS: usize = 200_000;
/// Largest spectrum frequency bound `k` of [`analyze`].
pub const MAX_ANALYZE_K: u32 = 256;

/// What `analyze` found (`analysis.json`, in this field order).
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// Where the points came from (as given).
    pub file: String,
    /// Points.
    pub n: usize,
    /// Dimensions.
    pub dims: usize,
    /// Every discrepancy by method name.
    pub discrepancy: BTreeMap<String, f64>,
    /// `(t, m)`: the first `2^m` points of dims (0, 1) are a `(t, m, 2)`-net in base 2 (2D sets
    /// of at least 2 points).
    pub net_t: Option<(u32, u32)>,
    /// Latin hypercube check of each of the first 8 dimensions.
    pub latin: Vec<BoxCheck>,
    /// One point per cell of the `sqrt(n) x sqrt(n)` grid (2D sets with square `n`).
    pub strata: Option<BoxCheck>,
    /// One point per Halton `2^-i x 3^-j` box (2D sets with `n = 2^i 3^j`).
    pub halton_boxes: Option<BoxCheck>,
    /// The worst 2D projection by CD (3 to 64 dimensions).
    pub worst_projection: Option<PairDiscrepancy>,
    /// Mean periodogram of dims 0-1 over `0 < |k| <= min(8, k)` (2D sets).
    pub low_frequency_power: Option<f64>,
    /// Largest periodogram value at `k != 0` and its frequency (2D sets).
    pub peak_power: Option<(f64, i32, i32)>,
    /// Radial average of the periodogram (2D sets; empty otherwise).
    pub radial: Vec<(f64, f64)>,
    /// The periodogram of dims 0-1, for its image (not written to JSON).
    #[serde(skip)]
    pub spectrum: Option<Spectrum>,
    /// Dims 0-1 of every point, for the scatter plot (not written to JSON).
    #[serde(skip)]
    pub scatter: Vec<(f64, f64)>,
}

/// Analyse a point set; `file` only names it in the result; the spectrum uses frequencies
/// `|k_x|, |k_y| <= k`.
pub fn analyze(ps: &PointSet, file: &str, k: u32) -> Result<Analysis, SpecError> {
    if k == 0 || k > MAX_ANALYZE_K {
        return Err(SpecError::field("k", k, "in 1..=256"));
    }
    if ps.n == 0 || ps.n > MAX_ANALYZE_POINTS {
        return Err(
            SpecError::field("n", ps.n, "in 1..=200000").with_hint("the discrepancies are O(n^2)")
        );
    }
    let two_d = ps.dims >= 2;
    let m = ps.n.ilog2();
    let mut a = Analysis {
        file: file.to_string(),
        n: ps.n,
        dims: ps.dims,
        discrepancy: Method::ALL
            .iter()
            .map(|&m| (m.name().to_string(), discrepancy(ps, m)))
            .collect(),
        net_t: (two_d && ps.n >= 2).then(|| (stratification::net_t(ps, 0, 1, m).unwrap_or(m), m)),
        latin: (0..ps.dims.min(8))
            .map(|k| stratification::latin(ps, k))
            .collect(),
        strata: None,
        halton_boxes: None,
        worst_projection: (3..=64)
            .contains(&ps.dims)
            .then(|| projection::worst(&projection::pairwise(ps, Method::Centered)))
            .flatten(),
        low_frequency_power: None,
        peak_power: None,
        radial: Vec::new(),
        spectrum: None,
        scatter: Vec::new(),
    };
    if two_d {
        boxes_and_spectrum(ps, k, &mut a);
    }
    Ok(a)
}

/// The 2D-only parts: strata, Halton boxes and the spectrum of dims 0-1.
fn boxes_and_spectrum(ps: &PointSet, k: u32, a: &mut Analysis) {
    let n = ps.n as u64;
    let side = n.isqrt();
    a.strata = (side * side == n).then(|| stratification::strata(ps, 0, 1, side, side));
    let (i, rest) = (n.trailing_zeros(), n >> n.trailing_zeros());
    a.halton_boxes = (0..40)
        .find(|&j| 3u64.pow(j) == rest)
        .filter(|&j| i + j > 0)
        .map(|j| stratification::halton_boxes(ps, 0, 1, i, j));
    let p2 = ps.project2(0, 1);
    let s = spectrum::periodogram(&p2, k);
    a.low_frequency_power = Some(spectrum::low_frequency_mean(&s, 8.0_f64.min(k as f64)));
    a.peak_power = Some(spectrum::peak(&s));
    a.radial = spectrum::radial(&s);
    a.scatter = p2.iter().map(|p| (p[0], p[1])).collect();
    a.spectrum = Some(s);
}

/// Write the plots of a 2D analysis (`scatter.png`, `spectrum.png`, `radial.png`, titled with
/// `stem`) and `analysis.json` into `dir`.
pub fn write_analysis(dir: &Path, stem: &str, a: &Analysis) -> Result<(), OutputError> {
    output::ensure_dir(dir)?;
    if let Some(s) = &a.spectrum {
        super::report::scatter_panels(
            &dir.join("scatter.png"),
            &[(format!("{stem}: dims 0-1, n={}", a.n), &a.scatter)],
            1,
            560,
        )?;
        super::report::spectrum_image(&dir.join("spectrum.png"), s, 4)?;
        let mut lp = LinePlot::new(format!("{stem}: radial power spectrum"), "|k|", "power");
        lp.log_y = true;
        lp.series.push(Series {
            label: stem.to_string(),
            points: a.radial.clone(),
            y_err: None,
            style: SeriesStyle::Line,
        });
        lp.write_png(&dir.join("radial.png"))?;
    }
    output::write_json(&dir.join("analysis.json"), a)
}
