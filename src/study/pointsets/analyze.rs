//! `analyze`: test a point set from outside (a CSV file from any sampler) with the study's
//! measures: every discrepancy (the L2 kinds and, for small sets, the exact star discrepancy), the
//! net quality (`(t, m, 2)` of the first `2^m` points of dimensions 0-1; for `n = 2^m` points the
//! exact t-value of every 2D projection and of the whole set, within work limits), Latin / strata /
//! Halton-box checks, the worst 2D projection, and the spectrum of dimensions 0-1.
//!
//! [`analyze`] is pure; [`mean_spectrum`] averages the spectra of several analyses (several
//! realisations of a randomised sampler, as pbrt's `pspec` does); [`write_analysis`] and
//! [`write_analyses`] write `analysis.json` and the scatter, spectrum and radial-spectrum plots.

use crate::output::plot::{LinePlot, Series, SeriesStyle};
use crate::output::{self, OutputError};
use crate::sampler::PointSet;
use crate::stats::discrepancy::{Method, discrepancy, star_discrepancy};
use crate::stats::nets::{self, PairT};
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
/// Work bound (point visits) of [`analyze`]'s exact star discrepancy: 2D sets up to about 16000
/// points, 3D up to about 640 (see [`star_discrepancy`]).
pub const ANALYZE_STAR_WORK: u64 = 1 << 28;
/// Work bound (point visits) of each of [`analyze`]'s exact t-values: all 2D projections together,
/// and the whole set (see [`nets::t_value`]).
pub const ANALYZE_NET_WORK: u64 = 1 << 28;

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
    /// The exact star discrepancy `D*_n` (open and closed anchored boxes) when the work
    /// `(n + 1)^(s - 1) n` is at most [`ANALYZE_STAR_WORK`].
    pub star_discrepancy: Option<f64>,
    /// For `n = 2^m` points: the t-value of every 2D projection as a `(t, m, 2)`-net in base 2
    /// (empty for other `n`, one dimension, or past [`ANALYZE_NET_WORK`]).
    pub projection_t: Vec<PairT>,
    /// For `n = 2^m` points: the t-value of the whole set as a `(t, m, s)`-net in base 2 (`None`
    /// for other `n` or past [`ANALYZE_NET_WORK`]).
    pub t_value: Option<u32>,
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
        star_discrepancy: star_discrepancy(ps, ANALYZE_STAR_WORK),
        projection_t: nets::projection_t_values(ps, ANALYZE_NET_WORK).unwrap_or_default(),
        t_value: nets::t_value(ps, &(0..ps.dims).collect::<Vec<_>>(), ANALYZE_NET_WORK).ok(),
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

/// The spectrum of dims 0-1 averaged over several analyses (the 2D ones), with its summaries.
#[derive(Debug, Clone, Serialize)]
pub struct MeanSpectrum {
    /// How many spectra were averaged.
    pub averaged: usize,
    /// Mean periodogram over `0 < |k| <= min(8, k)`.
    pub low_frequency_power: f64,
    /// Largest mean periodogram value at `k != 0` and its frequency.
    pub peak_power: (f64, i32, i32),
    /// Radial average of the mean periodogram.
    pub radial: Vec<(f64, f64)>,
    /// The mean periodogram (not written to JSON).
    #[serde(skip)]
    pub spectrum: Spectrum,
}

/// The mean of the periodograms `P(k) = |sum_i exp(-2 pi i k . x_i)|^2 / n` of several analyses
/// (each already normalised so that independent points give 1; the mean estimates the expected
/// power spectrum of a randomised sampler, as pbrt-v4's `pspec` tool does, Pharr, Jakob and
/// Humphreys, *PBRT* 4th ed., §8.2.2). `None` when no analysis has a spectrum.
pub fn mean_spectrum(analyses: &[Analysis]) -> Option<MeanSpectrum> {
    let spectra: Vec<Spectrum> = analyses.iter().filter_map(|a| a.spectrum.clone()).collect();
    if spectra.is_empty() {
        return None;
    }
    let s = spectrum::mean(&spectra);
    let k = s.k_max as f64;
    Some(MeanSpectrum {
        averaged: spectra.len(),
        low_frequency_power: spectrum::low_frequency_mean(&s, 8.0_f64.min(k)),
        peak_power: spectrum::peak(&s),
        radial: spectrum::radial(&s),
        spectrum: s,
    })
}

/// What [`write_analyses`] writes to `analysis.json` for several files.
#[derive(Serialize)]
struct Analyses<'a> {
    files: &'a [Analysis],
    mean_spectrum: Option<&'a MeanSpectrum>,
}

/// Write the analyses of several files into `dir`: `analysis.json` (`files`, each file's
/// analysis, and `mean_spectrum`), the scatter plot of the first 2D file, and the spectrum and
/// radial-spectrum plots of the mean spectrum (titled with `stem`).
pub fn write_analyses(
    dir: &Path,
    stem: &str,
    analyses: &[Analysis],
    mean: Option<&MeanSpectrum>,
) -> Result<(), OutputError> {
    output::ensure_dir(dir)?;
    if let Some(first) = analyses.iter().find(|a| a.spectrum.is_some()) {
        super::report::scatter_panels(
            &dir.join("scatter.png"),
            &[(
                format!("{stem}: {}, dims 0-1, n={}", first.file, first.n),
                &first.scatter,
            )],
            1,
            560,
        )?;
    }
    if let Some(m) = mean {
        super::report::spectrum_image(&dir.join("spectrum.png"), &m.spectrum, 4)?;
        let title = format!("{stem}: radial power spectrum, mean of {}", m.averaged);
        let mut lp = LinePlot::new(title, "|k|", "power");
        lp.log_y = true;
        lp.series.push(Series {
            label: stem.to_string(),
            points: m.radial.clone(),
            y_err: None,
            style: SeriesStyle::Line,
        });
        lp.write_png(&dir.join("radial.png"))?;
    }
    output::write_json(
        &dir.join("analysis.json"),
        &Analyses {
            files: analyses,
            mean_spectrum: mean,
        },
    )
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
