//! The lecture-figures report: `result.json`, scatter panels of the disk and hemisphere warps, the
//! polar-map histogram beside its Jacobian density on a log colour scale, and `README.md`.

use super::{Fraction, LectureResult, Spec};
use crate::output::plot::scatter_panels;
use crate::output::raster::{Canvas, viridis};
use crate::output::{Envelope, OutputError, write_json, write_text};
use std::path::Path;

fn frac(f: &Fraction) -> String {
    format!(
        "{:.4} (99 % interval [{:.4}, {:.4}]; theory {:.4}{})",
        f.measured,
        f.interval_99[0],
        f.interval_99[1],
        f.expected,
        if f.consistent { "" } else { ": INCONSISTENT" }
    )
}

fn p_value(p: Option<f64>) -> String {
    p.map_or("n/a".into(), |p| format!("{p:.3e}"))
}

/// Observed density beside the Jacobian density, one log10 colour scale over both (from the
/// smallest nonzero expected cell value to the largest value of either), with a colour bar.
fn polar_histogram_image(path: &Path, r: &LectureResult) -> Result<(), OutputError> {
    let h = &r.polar_histogram;
    let n = h.res as usize;
    let side = 8 * n as i64;
    let gap = 16;
    let bar = 24;
    let mut canvas = Canvas::new(
        (2 * side + 3 * gap + bar) as u32,
        (side + 2 * gap) as u32,
        [255, 255, 255],
    );
    let positive = |v: &&f64| **v > 0.0;
    let lo = h
        .expected_density
        .iter()
        .filter(positive)
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = h
        .observed_density
        .iter()
        .chain(&h.expected_density)
        .copied()
        .fold(0.0, f64::max);
    if !(lo.is_finite() && hi > lo) {
        return canvas.write_png(path);
    }
    let (llo, lhi) = (lo.log10(), hi.log10());
    let color = |v: f64| {
        if v > 0.0 {
            viridis(((v.log10() - llo) / (lhi - llo)).clamp(0.0, 1.0))
        } else {
            [0, 0, 0]
        }
    };
    canvas.draw_grid(&h.observed_density, n, [gap, gap, side, side], color);
    canvas.draw_grid(
        &h.expected_density,
        n,
        [2 * gap + side, gap, side, side],
        color,
    );
    let ramp: Vec<f64> = (0..64).map(|i| i as f64 / 63.0).collect();
    canvas.draw_grid(&ramp, 1, [3 * gap + 2 * side, gap, bar, side], viridis);
    canvas.write_png(path)
}

/// Write the lecture report into `dir`.
pub fn write(dir: &Path, spec: &Spec, r: &LectureResult) -> Result<(), OutputError> {
    write_json(
        &dir.join("result.json"),
        &Envelope::new("lecture", spec.seed, spec, r),
    )?;
    // Both figures look at their domain from above: the unit disk, directions by (x, y).
    let panels = |path: &Path, cols: usize, panels: Vec<(String, Vec<(f64, f64)>)>| {
        let refs: Vec<(String, &[(f64, f64)])> = panels
            .iter()
            .map(|(t, p)| (t.clone(), p.as_slice()))
            .collect();
        scatter_panels(path, &refs, [-1.0, 1.0, -1.0, 1.0], cols, 340)
    };
    panels(
        &dir.join("disk_warps.png"),
        3,
        r.disks
            .iter()
            .map(|d| {
                (
                    format!(
                        "{}: {:.3} inside r < 1/2",
                        d.warp, d.inner_fraction.measured
                    ),
                    d.points.iter().map(|p| (p.x, p.y)).collect(),
                )
            })
            .collect(),
    )?;
    panels(
        &dir.join("hemisphere_warps.png"),
        2,
        r.hemispheres
            .iter()
            .map(|h| {
                (
                    format!("{}: mean cos = {:.3}", h.warp, h.mean_cos[0]),
                    h.points.iter().map(|w| (w.x, w.y)).collect(),
                )
            })
            .collect(),
    )?;
    polar_histogram_image(&dir.join("polar_histogram.png"), r)?;
    write_text(&dir.join("README.md"), &markdown(spec, r))
}

/// The report's text: every figure with its numbers.
pub fn markdown(spec: &Spec, r: &LectureResult) -> String {
    let mut s = String::from("# The lecture's sampling figures\n\n");
    s.push_str(&format!(
        "Seed {}, {} samples per measured number, {} points per scatter panel. Verdict: **{}**{}\n\n",
        spec.seed,
        spec.samples,
        spec.scatter_points,
        if r.passed { "PASS" } else { "FAIL" },
        if r.failures.is_empty() {
            String::new()
        } else {
            format!(" ({})", r.failures.join("; "))
        }
    ));
    s.push_str(
        "## Disk warps: naive polar, sqrt polar, concentric\n\n![disk warps](disk_warps.png)\n\n",
    );
    s.push_str(
        "The naive map `r = u1` puts half its samples inside `r < 1/2` (a quarter of the area): \
         its density is `1/(2 pi r)`.\n\n| warp | fraction inside r < 1/2 |\n|---|---|\n",
    );
    for d in &r.disks {
        s.push_str(&format!("| {} | {} |\n", d.warp, frac(&d.inner_fraction)));
    }
    let h = &r.polar_histogram;
    s.push_str(&format!(
        "\n## The polar map's density through its Jacobian\n\n![polar histogram](polar_histogram.png)\n\n\
         Left: {} naive polar samples binned on {} x {} cells over [-1, 1]^2, as density (count / (N area)); \
         right: the density `1/(2 pi r)` from the Jacobian `|J| = 2 pi r`, averaged over each cell; \
         one log10 colour scale (bar on the right). Chi-square against `1/(2 pi r)`: p = {} ({}); \
         against the uniform claim `1/pi`: p = {} ({}).\n",
        h.samples,
        h.res,
        h.res,
        p_value(h.p_value_jacobian),
        if h.accepted_jacobian { "accepted" } else { "REJECTED" },
        p_value(h.p_value_uniform_claim),
        if h.rejected_uniform_claim { "rejected" } else { "NOT REJECTED" },
    ));
    let j = &r.rejection;
    s.push_str(&format!(
        "\n## Rejection sampling from the square\n\n{} accepted of {} candidates: acceptance {} \
         against pi/4; {:.4} uniforms per sample (theory 8/pi = {:.4}).\n",
        j.accepted,
        j.candidates,
        frac(&j.acceptance),
        j.uniforms_per_sample,
        8.0 / std::f64::consts::PI
    ));
    s.push_str("\n## Uniform vs cosine-weighted hemisphere (seen from above)\n\n![hemisphere warps](hemisphere_warps.png)\n\n| warp | mean cos theta (theory) | fraction with cos theta > 1/2 |\n|---|---|---|\n");
    for w in &r.hemispheres {
        s.push_str(&format!(
            "| {} | {:.4} +- {:.4} ({:.4}) | {} |\n",
            w.warp,
            w.mean_cos[0],
            w.mean_cos[1],
            w.mean_cos_expected,
            frac(&w.steep_fraction)
        ));
    }
    s
}
