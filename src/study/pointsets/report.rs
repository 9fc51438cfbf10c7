//! The point-set study's writer: `result.json`, the PNG figures (scatter gallery, spectra, radial
//! spectra, discrepancy convergence, projection heat maps, lecture figures) and `README.md`.
//! Every figure is drawn from the result struct alone.

use super::result::{PointsetsResult, ProjectionResult};
use super::spec::PointsetsSpec;
use super::summary::summary_markdown;
use crate::output::plot::{LinePlot, Series, SeriesStyle};
use crate::output::raster::{Canvas, viridis};
use crate::output::{self, Envelope, OutputError};
use crate::stats::spectrum::Spectrum;
use std::path::{Path, PathBuf};

/// Titled scatter panels of unit-square points into one PNG (see
/// [`crate::output::plot::scatter_panels`]).
pub fn scatter_panels(
    path: &Path,
    panels: &[(String, &[(f64, f64)])],
    cols: usize,
    cell: u32,
) -> Result<(), OutputError> {
    crate::output::plot::scatter_panels(path, panels, [0.0, 1.0, 0.0, 1.0], cols, cell)
}

/// The periodogram as an image: `log10 P` mapped through viridis over `[-2, 1]` (0.01 to 10 times
/// the white-noise level), DC at the centre, `k_y` up.
pub fn spectrum_image(path: &Path, s: &Spectrum, scale: u32) -> Result<(), OutputError> {
    let side = s.side();
    let scale = scale.max(1) as usize;
    let mut canvas = Canvas::new((side * scale) as u32, (side * scale) as u32, [0, 0, 0]);
    let grid: Vec<f64> = s
        .power
        .iter()
        .map(|&p| ((p.max(1e-3).log10() + 2.0) / 3.0).clamp(0.0, 1.0))
        .collect();
    let w = (side * scale) as i64;
    canvas.draw_grid(&grid, side, [0, 0, w, w], viridis);
    canvas.write_png(path)
}

/// A d x d heat map of pairwise projection discrepancies (diagonal black), `scale` pixels per cell,
/// colour = value / max.
fn projection_image(path: &Path, p: &ProjectionResult, scale: u32) -> Result<(), OutputError> {
    let d = p.dims;
    let max = p.worst.value.max(f64::MIN_POSITIVE);
    let mut grid = vec![f64::NAN; d * d];
    for q in &p.pairs {
        let v = q.value / max;
        grid[(d - 1 - q.a) * d + q.b] = v;
        grid[(d - 1 - q.b) * d + q.a] = v;
    }
    let w = (d as u32 * scale) as i64;
    let mut canvas = Canvas::new(w as u32, w as u32, [0, 0, 0]);
    canvas.draw_grid(&grid, d, [0, 0, w, w], |v| {
        if v.is_nan() { [0, 0, 0] } else { viridis(v) }
    });
    canvas.write_png(path)
}

/// The files written so far, in order (what [`write_report`] returns).
struct Files<'a> {
    dir: &'a Path,
    list: Vec<PathBuf>,
}

impl Files<'_> {
    fn add(&mut self, name: &str) -> PathBuf {
        let p = self.dir.join(name);
        self.list.push(p.clone());
        p
    }
}

/// Low-discrepancy sequences, plotted apart from the patterns so each plot has distinct colours.
fn is_qmc(id: &str) -> bool {
    id.starts_with("halton") || id.starts_with("sobol")
}

/// Write `result.json`, the plots and `README.md` into `dir`; returns the files written.
pub fn write_report(
    dir: &Path,
    spec: &PointsetsSpec,
    result: &PointsetsResult,
) -> Result<Vec<PathBuf>, OutputError> {
    output::ensure_dir(dir)?;
    let mut files = Files {
        dir,
        list: Vec::new(),
    };
    output::write_json(
        &files.add("result.json"),
        &Envelope::new("pointsets", spec.seed, spec, result),
    )?;
    write_spectra(&mut files, result)?;
    write_convergence(&mut files, spec, result)?;
    write_projections(&mut files, result)?;
    write_lecture(&mut files, result)?;
    output::write_text(&files.add("README.md"), &summary_markdown(spec, result))?;
    Ok(files.list)
}

/// The scatter gallery, each sampler's spectrum image and the radial spectra.
fn write_spectra(files: &mut Files, result: &PointsetsResult) -> Result<(), OutputError> {
    let panels: Vec<(String, &[(f64, f64)])> = result
        .samplers
        .iter()
        .map(|s| {
            let cd = s
                .discrepancy
                .get("cd")
                .map(|m| format!(", CD={:.2e}", m.mean))
                .unwrap_or_default();
            (format!("{}{cd}", s.id), s.scatter.as_slice())
        })
        .collect();
    scatter_panels(&files.add("scatter_all.png"), &panels, 5, 240)?;
    for s in &result.samplers {
        spectrum_image(
            &files.add(&format!("spectrum_{}.png", s.id)),
            &s.spectrum,
            3,
        )?;
    }
    for (file, title, want_qmc) in [
        (
            "radial_spectra.png",
            "Radial power spectrum: random and stratified patterns",
            false,
        ),
        (
            "radial_spectra_qmc.png",
            "Radial power spectrum: Halton and Sobol",
            true,
        ),
    ] {
        let mut radial = LinePlot::new(title, "|k|", "mean periodogram (1 = white noise)");
        radial.log_y = true;
        radial.size = (1000, 600);
        // Floored at 1e-3 for display: a grid's zeros would otherwise squash the axis.
        for s in result.samplers.iter().filter(|s| is_qmc(&s.id) == want_qmc) {
            radial.series.push(Series {
                label: s.id.clone(),
                points: s.radial.iter().map(|&(k, p)| (k, p.max(1e-3))).collect(),
                y_err: None,
                style: SeriesStyle::Line,
            });
        }
        if !radial.series.is_empty() {
            radial.write_png(&files.add(file))?;
        }
    }
    Ok(())
}

/// Discrepancy against n, split like the radial spectra, with `n^-1/2` and `n^-1` guides
/// through the first point.
fn write_convergence(
    files: &mut Files,
    spec: &PointsetsSpec,
    result: &PointsetsResult,
) -> Result<(), OutputError> {
    let label = spec.convergence.method.label();
    for (file, want_qmc) in [
        ("discrepancy_convergence.png", false),
        ("discrepancy_convergence_qmc.png", true),
    ] {
        let title = format!("{label} vs n (mean over {} replicates)", spec.replicates);
        let mut conv = LinePlot::new(title, "n", label);
        conv.log_x = true;
        conv.log_y = true;
        conv.size = (1000, 600);
        for c in result
            .convergence
            .iter()
            .filter(|c| is_qmc(&c.sampler) == want_qmc)
        {
            conv.series.push(Series {
                label: format!("{} (slope {:.2})", c.sampler, c.slope),
                points: c.points.iter().map(|&(n, v)| (n as f64, v)).collect(),
                y_err: None,
                style: SeriesStyle::Line,
            });
        }
        if let Some(&(n0, v0)) = result.convergence.first().and_then(|c| c.points.first()) {
            let n1 = result.convergence[0].points.last().map_or(n0, |p| p.0) as f64;
            for (label, e) in [("n^-1/2", -0.5), ("n^-1", -1.0)] {
                conv.series.push(Series {
                    label: label.into(),
                    points: vec![(n0 as f64, v0), (n1, v0 * (n1 / n0 as f64).powf(e))],
                    y_err: None,
                    style: SeriesStyle::Guide,
                });
            }
        }
        if !conv.series.is_empty() {
            conv.write_png(&files.add(file))?;
        }
    }
    Ok(())
}

/// The pair heat map of each projection sampler and the scatter of every worst pair.
fn write_projections(files: &mut Files, result: &PointsetsResult) -> Result<(), OutputError> {
    for p in &result.projections {
        projection_image(&files.add(&format!("projections_{}.png", p.sampler)), p, 12)?;
    }
    let worst: Vec<(String, &[(f64, f64)])> = result
        .projections
        .iter()
        .map(|p| {
            (
                format!(
                    "{}: dims ({},{}) {:.2e}",
                    p.sampler, p.worst.a, p.worst.b, p.worst.value
                ),
                p.worst_points.as_slice(),
            )
        })
        .collect();
    scatter_panels(&files.add("worst_projections.png"), &worst, 3, 300)
}

/// The lecture's two figures.
fn write_lecture(files: &mut Files, result: &PointsetsResult) -> Result<(), OutputError> {
    let lec = &result.lecture;
    let p1: Vec<(String, &[(f64, f64)])> = lec
        .rng_vs_halton23
        .iter()
        .map(|p| (format!("{}: CD={:.2e}", p.label, p.cd), p.points.as_slice()))
        .collect();
    scatter_panels(&files.add("lecture_rng_vs_halton23.png"), &p1, 2, 380)?;
    let p2: Vec<(String, &[(f64, f64)])> = lec
        .halton_high_pair
        .iter()
        .map(|p| (format!("{}: CD={:.2e}", p.label, p.cd), p.points.as_slice()))
        .collect();
    let name = format!("lecture_halton_{}_{}.png", lec.bases[0], lec.bases[1]);
    scatter_panels(&files.add(&name), &p2, 2, 380)
}
