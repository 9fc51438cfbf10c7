//! Files of a chi-square run: `result.json` and, per case, a PNG with the observed counts, the
//! expected counts, their standardised difference `(O - E) / sqrt(E)` side by side (as Nori's
//! warptest shows them) and a scatter of the first points; plus `index.html`.

use super::plot::{Canvas, diverging, viridis};
use super::{Envelope, ReportError, write_json, write_text};
use crate::stats::chi2::Outcome;
use crate::study::chi2::{Spec, SuiteResult};
use std::path::Path;

/// Path (relative to the report directory) of case `i`'s plot.
pub fn plot_name(i: usize, id: &str) -> String {
    format!("plots/{i:03}_{id}.png")
}

/// Draw one case's panels (fast raster, no text: the HTML index labels them).
pub fn draw_case(o: &Outcome) -> Option<Canvas> {
    let h = o.histogram.as_ref()?;
    let (nx, ny) = (h.nx as usize, h.ny as usize);
    // Each panel ~ 240 px wide, aspect of the grid (sphere: phi by z, 2:1).
    let pw: i64 = 240;
    let ph: i64 = if o.domain == crate::stats::domain::Domain::Sphere {
        120
    } else if ny == 1 {
        60
    } else {
        240
    };
    let gap = 8;
    let mut c = Canvas::new(
        (4 * pw + 5 * gap) as u32,
        (ph + 2 * gap) as u32,
        [255, 255, 255],
    );
    let scale = h
        .expected
        .iter()
        .copied()
        .fold(0.0f64, f64::max)
        .max(h.observed.iter().copied().max().unwrap_or(0) as f64)
        .max(1.0);
    let obs: Vec<f64> = h.observed.iter().map(|&v| v as f64 / scale).collect();
    let exp: Vec<f64> = h.expected.iter().map(|&v| v / scale).collect();
    let diff: Vec<f64> = h
        .observed
        .iter()
        .zip(&h.expected)
        .map(|(&o, &e)| {
            if e > 0.0 {
                (o as f64 - e) / e.sqrt() / 4.0
            } else if o > 0 {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    c.draw_grid(&obs, nx, [gap, gap, pw, ph], viridis);
    c.draw_grid(&exp, nx, [2 * gap + pw, gap, pw, ph], viridis);
    c.draw_grid(&diff, nx, [3 * gap + 2 * pw, gap, pw, ph], diverging);
    // Scatter of the first points over the same parameter rectangle.
    let x0 = 4 * gap + 3 * pw;
    c.fill_rect(x0, gap, x0 + pw, gap + ph, [245, 245, 245]);
    let (lo, hi) = match o.domain {
        crate::stats::domain::Domain::Line { min, max } => {
            (glam::DVec2::new(min, 0.0), glam::DVec2::new(max, 1.0))
        }
        crate::stats::domain::Domain::Plane { min, max } => (min, max),
        crate::stats::domain::Domain::Sphere => (
            glam::DVec2::new(0.0, -1.0),
            glam::DVec2::new(crate::math::TAU, 1.0),
        ),
    };
    for (k, p) in o.points.iter().enumerate() {
        let t = (*p - lo) / (hi - lo);
        // On a line, spread points vertically by index so density is visible.
        let ty = if ny == 1 {
            (k as f64 + 0.5) / o.points.len().max(1) as f64
        } else {
            t.y
        };
        let px = x0 + (t.x * (pw - 1) as f64).round() as i64;
        let py = gap + ((1.0 - ty) * (ph - 1) as f64).round() as i64;
        c.put(px, py, [20, 20, 120]);
    }
    Some(c)
}

/// Write `result.json`, the per-case plots (if `plots`) and `index.html` under `dir`.
pub fn write(
    dir: &Path,
    spec: &Spec,
    result: &SuiteResult,
    plots: bool,
) -> Result<(), ReportError> {
    if !plots {
        return write_json(
            &dir.join("result.json"),
            &Envelope::new("chi2", spec.seed, spec, result),
        );
    }
    use rayon::prelude::*;
    let plot_dir = dir.join("plots");
    super::ensure_dir(&plot_dir)?;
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
    let (json, pngs) = rayon::join(
        || {
            write_json(
                &dir.join("result.json"),
                &Envelope::new("chi2", spec.seed, spec, result),
            )
        },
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
                            Err(ReportError::Io {
                                path: dir.join(name),
                                source: e,
                            })
                        }
                        _ => Ok(()),
                    },
                })
        },
    );
    json?;
    pngs?;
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
            "<tr><td>{}{}<br><small>{}</small></td><td>{} / {}</td><td>{}</td><td class={}>{}</td><td><img src=\"{}\" loading=lazy></td></tr>\n",
            super::index::esc(&o.name),
            if c.planted { " <b>(planted)</b>" } else { "" },
            super::index::esc(&c.defect.clone().unwrap_or_else(|| o.reason.clone())),
            o.statistic.map_or("-".into(), |s| format!("{s:.1}")),
            o.dof.map_or("-".into(), |d| d.to_string()),
            o.p_value.map_or("-".into(), |p| format!("{p:.3e}")),
            if c.pass { "pass" } else { "fail" },
            if c.pass { if o.accepted { "accepted" } else { "rejected" } } else { "FAIL" },
            plot_name(i, &c.id)
        ));
    }
    html.push_str("</table>\n");
    write_text(&dir.join("index.html"), &html)
}
