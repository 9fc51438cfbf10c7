//! The render study's writer: `result.json`, the reference and grid PNGs, the image of each
//! curve, and the RMSE and relative-MSE plots.

use super::outcome::{Curve, Outcome};
use super::{Spec, StudyError};
use crate::output::plot::{LinePlot, Series, SeriesStyle};
use crate::render::film::Image;
use crate::study::WriteOptions;
use std::path::Path;

/// Write every file of a run into `dir` (plots only when `opts.plots`).
pub fn write(dir: &Path, spec: &Spec, r: &Outcome, opts: WriteOptions) -> Result<(), StudyError> {
    crate::output::ensure_dir(dir)?;
    for (c, img) in r.curves.iter().zip(&r.images.grid) {
        img.write_png(&dir.join(&c.grid_image))?;
    }
    r.images.reference.write_png(&dir.join("reference.png"))?;
    let grid: Vec<(String, &Image)> = r
        .curves
        .iter()
        .zip(&r.images.grid)
        .map(|(c, img)| (format!("{} / {}", c.strategy, c.sampler), img))
        .collect();
    write_grid(
        &dir.join(&r.grid),
        &grid,
        spec.samplers.len(),
        spec.grid_spp,
    )?;
    if opts.plots {
        write_plots(dir, &r.curves, &r.images.scene_name)?;
    }
    let env = crate::output::Envelope::new("render", spec.seed, spec, r);
    crate::output::write_json(&dir.join("result.json"), &env)?;
    Ok(())
}

/// The RMSE and relative-MSE plots (PNG and SVG), log-log, with one-standard-error bars.
fn write_plots(dir: &Path, curves: &[Curve], name: &str) -> Result<(), StudyError> {
    for (metric, file) in [("RMSE", "rmse"), ("relative MSE", "relmse")] {
        let mut p = LinePlot::new(
            format!("{name}: {metric} against the reference"),
            "samples per pixel",
            metric,
        );
        p.log_x = true;
        p.log_y = true;
        for c in curves {
            let pts = c
                .points
                .iter()
                .map(|q| {
                    (
                        q.spp as f64,
                        if file == "rmse" { q.rmse } else { q.rel_mse },
                    )
                })
                .collect();
            let label = if file == "rmse" {
                format!(
                    "{} / {} (slope {:.3} ± {:.3})",
                    c.strategy, c.sampler, c.slope, c.slope_se
                )
            } else {
                format!("{} / {}", c.strategy, c.sampler)
            };
            // Error bars: one standard error (over pixels) of each point.
            let err = c
                .points
                .iter()
                .map(|q| {
                    if file == "rmse" {
                        q.rmse_se
                    } else {
                        q.rel_mse_se
                    }
                })
                .collect();
            p.series.push(Series {
                label,
                points: pts,
                y_err: Some(err),
                style: SeriesStyle::Line,
            });
        }
        // Guide: the N^-1/2 (RMSE) or N^-1 (MSE) rate through the first curve's last point.
        if let Some(c) = curves.first()
            && let Some(last) = c.points.last()
        {
            let (k, y) = if file == "rmse" {
                (-0.5, last.rmse)
            } else {
                (-1.0, last.rel_mse)
            };
            let pts = c
                .points
                .iter()
                .map(|q| (q.spp as f64, y * (q.spp as f64 / last.spp as f64).powf(k)))
                .collect();
            p.series.push(Series {
                label: format!("N^{k}"),
                points: pts,
                y_err: None,
                style: SeriesStyle::Guide,
            });
        }
        p.write_png(&dir.join(format!("{file}.png")))?;
        p.write_svg(&dir.join(format!("{file}.svg")))?;
    }
    Ok(())
}

/// Images in a table with a caption strip above each (drawn with plotters' embedded font):
/// `cols` per row, so a study's strategies are the rows and its samplers the columns (the
/// lecture's side-by-side comparison at one spp).
fn write_grid(
    path: &Path,
    images: &[(String, &Image)],
    cols: usize,
    spp: u32,
) -> Result<(), StudyError> {
    use plotters::prelude::*;
    let Some((_, first)) = images.first() else {
        return Ok(());
    };
    let (iw, ih) = (first.width.max(240), first.height.max(240));
    let cap = 40u32;
    let cols = cols.clamp(1, images.len());
    let rows = images.len().div_ceil(cols);
    let (w, h) = (iw * cols as u32, (ih + cap) * rows as u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let origin = |k: usize| ((k % cols) as u32 * iw, (k / cols) as u32 * (ih + cap));
    for (k, (_, img)) in images.iter().enumerate() {
        // Nearest-neighbour upscale of small images so captions fit.
        let rgb = img.to_srgb8();
        let (x0, y0) = origin(k);
        for y in 0..ih {
            for x in 0..iw {
                let (sx, sy) = (x * img.width / iw, y * img.height / ih);
                let s = ((sy * img.width + sx) * 3) as usize;
                let d = (((y0 + y + cap) * w + x0 + x) * 3) as usize;
                buf[d..d + 3].copy_from_slice(&rgb[s..s + 3]);
            }
        }
    }
    crate::output::plot::ensure_fonts();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| crate::output::OutputError::Plot {
            path: path.into(),
            msg: e.to_string(),
        };
        for (k, (label, _)) in images.iter().enumerate() {
            let style = TextStyle::from(("sans-serif", 14).into_font()).color(&BLACK);
            let (strategy, sampler) = label.split_once(" / ").unwrap_or((label, ""));
            let (x0, y0) = origin(k);
            let (x, y) = (x0 as i32 + 6, y0 as i32);
            root.draw(&Text::new(strategy.to_string(), (x, y + 4), style.clone()))
                .map_err(err)?;
            root.draw(&Text::new(
                format!("{sampler}, {spp} spp"),
                (x, y + 21),
                style,
            ))
            .map_err(err)?;
        }
        root.present()
            .map_err(|e| crate::output::OutputError::Plot {
                path: path.into(),
                msg: e.to_string(),
            })?;
    }
    crate::output::write_png_rgb(path, w, h, &buf)?;
    Ok(())
}
