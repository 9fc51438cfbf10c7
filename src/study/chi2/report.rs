//! Files of a chi-square run: `result.json` and, per case, a PNG with the observed counts, the
//! expected counts, their standardised difference `(O - E) / sqrt(E)` side by side (as Nori's
//! warptest shows them) and a scatter of the first points; plus `index.html`.

use super::{Spec, SuiteResult};
use crate::output::raster::{IndexedCanvas, diverging, viridis};
use crate::output::{Envelope, OutputError, write_json, write_text};
use crate::stats::chi2::Outcome;
use std::path::Path;

/// Path (relative to the report directory) of case `i`'s plot.
pub fn plot_name(i: usize, id: &str) -> String {
    format!("plots/{i:03}_{id}.png")
}

/// Colours of the case plots: background, scatter background, scatter points, then
/// [`VIRIDIS_LEVELS`] levels of viridis and [`DIVERGING_LEVELS`] of the diverging map (an odd
/// count, so that a standardised difference of 0 is exactly white).
const VIRIDIS_LEVELS: usize = 128;
const DIVERGING_LEVELS: usize = 125;
const VIRIDIS0: usize = 3;
const DIVERGING0: usize = VIRIDIS0 + VIRIDIS_LEVELS;

fn case_palette() -> Vec<[u8; 3]> {
    let mut p = vec![[255, 255, 255], [245, 245, 245], [20, 20, 120]];
    p.extend((0..VIRIDIS_LEVELS).map(|k| viridis(k as f64 / (VIRIDIS_LEVELS - 1) as f64)));
    let half = (DIVERGING_LEVELS / 2) as f64;
    p.extend((0..DIVERGING_LEVELS).map(|k| diverging(k as f64 / half - 1.0)));
    p
}

/// Palette index of `t` in [0, 1] on viridis (non-finite values take the low end, as
/// [`viridis`] does).
fn viridis_index(t: f64) -> u8 {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    (VIRIDIS0 + round_non_negative(t * (VIRIDIS_LEVELS - 1) as f64)) as u8
}

/// `x.round() as usize` for `x >= 0`: `round` is a libm call on baseline x86-64 (no SSE4.1),
/// and the maps below run once per cell, 15 000 times for a sphere case.
#[inline]
fn round_non_negative(x: f64) -> usize {
    (x + 0.5) as usize
}

/// Palette index of `t` in [-1, 1] on the diverging map (non-finite values are white).
fn diverging_index(t: f64) -> u8 {
    let t = if t.is_finite() {
        t.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let half = (DIVERGING_LEVELS / 2) as f64;
    (DIVERGING0 + round_non_negative((t + 1.0) * half)) as u8
}

/// Draw one case's panels (fast palette raster, no text: the HTML index labels them).
pub fn draw_case(o: &Outcome) -> Option<IndexedCanvas> {
    let h = o.histogram.as_ref()?;
    Some(draw_panels(
        o.domain,
        [h.nx, h.ny],
        &h.observed,
        &h.expected,
        &o.points,
    ))
}

/// The four panels of a histogram of `n = [nx, ny]` cells on `domain`: observed counts,
/// expected counts, `(O - E) / sqrt(E)` and a scatter of `points` (the BSDF gate's heat maps
/// use it too).
pub fn draw_panels(
    domain: crate::stats::domain::Domain,
    [nx, ny]: [u32; 2],
    observed: &[u64],
    expected: &[f64],
    points: &[glam::DVec2],
) -> IndexedCanvas {
    let (nx, ny) = (nx as usize, ny as usize);
    // Each panel ~ 240 px wide, aspect of the grid (sphere: phi by z, 2:1).
    let pw: i64 = 240;
    let ph: i64 = if domain == crate::stats::domain::Domain::Sphere {
        120
    } else if ny == 1 {
        60
    } else {
        240
    };
    // A 6-pixel gap keeps a sphere case's canvas (990 x 132) under glibc's 128 KiB threshold for
    // fresh mmap'd (page-faulting) allocations.
    let gap = 6;
    let mut c = IndexedCanvas::new(
        (4 * pw + 5 * gap) as u32,
        (ph + 2 * gap) as u32,
        case_palette(),
        0,
    );
    let scale = expected
        .iter()
        .copied()
        .fold(0.0f64, f64::max)
        .max(observed.iter().copied().max().unwrap_or(0) as f64)
        .max(1.0);
    let (obs, exp) = (observed, expected);
    c.draw_grid(nx, ny, [gap, gap, pw, ph], |i| {
        viridis_index(obs[i] as f64 / scale)
    });
    c.draw_grid(nx, ny, [2 * gap + pw, gap, pw, ph], |i| {
        viridis_index(exp[i] / scale)
    });
    c.draw_grid(nx, ny, [3 * gap + 2 * pw, gap, pw, ph], |i| {
        let (o, e) = (obs[i] as f64, exp[i]);
        diverging_index(if e > 0.0 {
            (o - e) / e.sqrt() / 4.0
        } else if o > 0.0 {
            1.0
        } else {
            0.0
        })
    });
    // Scatter of the first points over the same parameter rectangle.
    let x0 = 4 * gap + 3 * pw;
    c.fill_rect(x0, gap, x0 + pw, gap + ph, 1);
    let (lo, hi) = match domain {
        crate::stats::domain::Domain::Line { min, max } => {
            (glam::DVec2::new(min, 0.0), glam::DVec2::new(max, 1.0))
        }
        crate::stats::domain::Domain::Plane { min, max } => (min, max),
        crate::stats::domain::Domain::Sphere => (
            glam::DVec2::new(0.0, -1.0),
            glam::DVec2::new(crate::math::TAU, 1.0),
        ),
    };
    for (k, p) in points.iter().enumerate() {
        let t = (*p - lo) / (hi - lo);
        // On a line, spread points vertically by index so density is visible.
        let ty = if ny == 1 {
            (k as f64 + 0.5) / points.len().max(1) as f64
        } else {
            t.y
        };
        // Points of the domain have t in [0, 1] (the clamp keeps a stray one on the frame).
        let px = x0 + round_non_negative(t.x.clamp(0.0, 1.0) * (pw - 1) as f64) as i64;
        let py = gap + round_non_negative((1.0 - ty).clamp(0.0, 1.0) * (ph - 1) as f64) as i64;
        c.put(px, py, 2);
    }
    c
}

/// Write `result.json`, the per-case plots (if `plots`) and `index.html` under `dir`.
pub fn write(
    dir: &Path,
    spec: &Spec,
    result: &SuiteResult,
    plots: bool,
) -> Result<(), OutputError> {
    if !plots {
        return write_json(
            &dir.join("result.json"),
            &Envelope::new("chi2", spec.seed, spec, result),
        );
    }
    use rayon::prelude::*;
    let plot_dir = dir.join("plots");
    crate::output::ensure_dir(&plot_dir)?;
    // Plots of an earlier run (other cases, other indices) must not linger next to this one; only
    // stale files are removed, so a repeated run touches nothing it does not rewrite.
    let names: Vec<String> = result
        .cases
        .iter()
        .enumerate()
        .map(|(i, c)| plot_name(i, &c.id))
        .collect();
    if let Ok(entries) = std::fs::read_dir(&plot_dir) {
        for e in entries.flatten() {
            let rel = format!("plots/{}", e.file_name().to_string_lossy());
            if !names.contains(&rel) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    // The files are independent: write them in parallel (file creation dominates small writes).
    // The plots take longest, so this thread draws them and the JSON is the half another thread
    // may take: this thread then never waits for (or has to be woken by) the other one.
    let (pngs, json) = rayon::join(
        || {
            result
                .cases
                .par_iter()
                .zip(&names)
                .try_for_each(|(c, name)| match draw_case(&c.outcome) {
                    Some(canvas) => canvas.write_png(&dir.join(name)),
                    // Nothing to draw this time: an earlier run's plot of this case must go.
                    None => match std::fs::remove_file(dir.join(name)) {
                        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                            Err(OutputError::Io {
                                path: dir.join(name),
                                source: e,
                            })
                        }
                        _ => Ok(()),
                    },
                })
        },
        || {
            write_json(
                &dir.join("result.json"),
                &Envelope::new("chi2", spec.seed, spec, result),
            )
        },
    );
    json?;
    pngs?;
    // The BSDF part's consistency table, heat maps and furnace plots, as the `bsdf` kind writes
    // them.
    if let Some(b) = &result.bsdf {
        crate::study::bsdf::report::write(
            &dir.join("bsdf"),
            &super::suite::gate_bsdf_spec(spec),
            b,
            true,
        )?;
    }
    // Last, so that it never points at a plot that failed to be written.
    write_text(&dir.join("index.html"), &index_html(spec, result))
}

/// The index page of a chi-square run: the verdict, and per case its statistic and plot.
fn index_html(spec: &Spec, result: &SuiteResult) -> String {
    let mut html = String::from(
        "<!doctype html><meta charset=utf-8><title>mcverify chi-square</title>\n<style>body{font-family:sans-serif;margin:2em}td{padding:2px 8px;vertical-align:top}.fail{color:#b00}.pass{color:#070}</style>\n",
    );
    html.push_str(&format!(
        "<h1>Chi-square gate</h1><p>{} samples per test, seed {}, family-wise alpha {} (Sidak: {:.3e} per test over {} tests). Verdict: <b class={}>{}</b>.</p>\n",
        spec.samples,
        spec.seed,
        result.alpha,
        result.alpha_per_test,
        result.tests,
        if result.passed { "pass" } else { "fail" },
        if result.passed { "PASS" } else { "FAIL" }
    ));
    html.push_str("<p>Panels: observed counts | expected counts (exact cell integrals) | (O - E)/sqrt(E) (blue below, red above, saturating at 4) | first points. Sphere panels are (phi, z = cos theta).</p>\n<table>\n<tr><th>case</th><th>chi2 / dof</th><th>p</th><th>verdict</th><th>plot</th></tr>\n");
    for (i, c) in result.cases.iter().enumerate() {
        let o = &c.outcome;
        html.push_str(&format!(
            "<tr><td>{}{}<br><small>{}</small></td><td>{} / {}</td><td>{}</td><td class={}>{}</td><td>{}</td></tr>\n",
            crate::output::html::esc(&o.name),
            if c.planted { " <b>(planted)</b>" } else { "" },
            crate::output::html::esc(&c.defect.clone().unwrap_or_else(|| o.reason.clone())),
            o.statistic.map_or("-".into(), |s| format!("{s:.1}")),
            o.dof.map_or("-".into(), |d| d.to_string()),
            o.p_value.map_or("-".into(), |p| format!("{p:.3e}")),
            if c.pass { "pass" } else { "fail" },
            if c.pass { if o.accepted { "accepted" } else { "rejected" } } else { "FAIL" },
            // A case rejected before binning (a NaN, a negative density) has no histogram and so
            // no plot: the cell says so instead of pointing at a missing file.
            if o.histogram.is_some() {
                format!("<img src=\"{}\" loading=lazy>", plot_name(i, &c.id))
            } else {
                "no histogram (rejected before binning)".to_string()
            }
        ));
    }
    html.push_str("</table>\n");
    if let Some(b) = &result.bsdf {
        html.push_str(&format!(
            "<h2>BSDFs</h2><p>{} models through the BSDF adapter at {} chi-square samples and {} checked samples per incident direction, every statistical test at the gate's level. Consistency table, heat maps and furnace plots: <a href=\"bsdf/summary.md\">bsdf/summary.md</a>.</p>\n<table>\n<tr><th>model</th><th>expected check</th><th>rejected by</th><th>verdict</th></tr>\n",
            b.models.len(),
            super::suite::BSDF_SAMPLES,
            super::suite::BSDF_CHECKS,
        ));
        for m in &b.models {
            html.push_str(&format!(
                "<tr><td>{}{}<br><small>{}</small></td><td>{}</td><td>{}</td><td class={}>{}</td></tr>\n",
                crate::output::html::esc(&m.name),
                if m.planted { " <b>(planted)</b>" } else { "" },
                crate::output::html::esc(&m.reason),
                m.expected_check.as_deref().unwrap_or("-"),
                m.check.as_deref().unwrap_or("(accepted)"),
                if m.pass { "pass" } else { "fail" },
                if m.pass { "pass" } else { "FAIL" },
            ));
        }
        html.push_str("</table>\n");
    }
    html
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_levels_hit_the_maps_ends_and_zero_is_white() {
        let p = case_palette();
        assert_eq!(p.len(), 256);
        assert_eq!(p[viridis_index(0.0) as usize], viridis(0.0));
        assert_eq!(p[viridis_index(1.0) as usize], viridis(1.0));
        assert_eq!(p[viridis_index(f64::NAN) as usize], viridis(0.0));
        assert_eq!(p[diverging_index(0.0) as usize], [255, 255, 255]);
        assert_eq!(p[diverging_index(-7.0) as usize], diverging(-1.0));
        assert_eq!(p[diverging_index(1.0) as usize], diverging(1.0));
    }
}
