//! Files of the BSDF gate: `result.json`, `summary.md` (the verdicts, the consistency table of
//! every model x incident direction with each check's status, the three p-values and the albedo,
//! the detection ladder), per (model, direction) a heat map of the chi-square test (observed |
//! expected | (O - E)/sqrt(E), the chi-square gate's panels), and per model a furnace plot: the
//! albedo against theta_i, the cubature as a line and the mean weight as points with 2-standard-
//! error bars.

use super::{BsdfResult, ModelResult, Spec};
use crate::output::plot::{LinePlot, Series, SeriesStyle};
use crate::output::{Envelope, OutputError, ensure_dir, write_json, write_text};
use crate::stats::domain::Domain;
use crate::study::chi2::report::draw_panels;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The checks in the order the adapter runs them (columns of the consistency table).
const CHECKS: [&str; 11] = [
    "input",
    "sample",
    "values",
    "sample pdf",
    "weight",
    "reachability",
    "support",
    "reciprocity",
    "normalisation",
    "distribution",
    "furnace",
];

/// File name of model `m`'s heat map at direction `k`.
pub fn heatmap_name(m: usize, id: &str, k: usize) -> String {
    format!("plots/{m:02}_{id}_wi{k}.png")
}

/// File name of model `m`'s furnace plot.
pub fn furnace_name(m: usize, id: &str) -> String {
    format!("furnace/{m:02}_{id}.png")
}

/// Write `result.json`, `summary.md` and (if `plots`) the heat maps and furnace plots.
pub fn write(dir: &Path, spec: &Spec, r: &BsdfResult, plots: bool) -> Result<(), OutputError> {
    write_json(
        &dir.join("result.json"),
        &Envelope::new("bsdf", spec.seed, spec, r),
    )?;
    let mut drawn = Vec::new();
    if plots {
        ensure_dir(&dir.join("plots"))?;
        ensure_dir(&dir.join("furnace"))?;
        let jobs: Vec<(String, &ModelResult, usize)> = r
            .models
            .iter()
            .enumerate()
            .flat_map(|(m, mr)| {
                (0..mr.histograms.len())
                    .filter(|&k| mr.histograms[k].is_some())
                    .map(move |k| (heatmap_name(m, &mr.id, k), mr, k))
            })
            .collect();
        jobs.par_iter().try_for_each(|(name, mr, k)| {
            let h = mr.histograms[*k].as_ref().expect("filtered above");
            draw_panels(Domain::Sphere, [h.nx, h.ny], &h.observed, &h.expected, &[])
                .write_png(&dir.join(name))
        })?;
        drawn.extend(jobs.iter().map(|j| j.0.clone()));
        for (m, mr) in r.models.iter().enumerate() {
            if let Some(p) = furnace_plot(mr) {
                let name = furnace_name(m, &mr.id);
                p.write_png(&dir.join(&name))?;
                drawn.push(name);
            }
        }
    }
    write_text(&dir.join("summary.md"), &summary(spec, r, plots))
}

/// Albedo against theta_i: the cubature (line) and the mean weight (points, 2 SE bars).
fn furnace_plot(m: &ModelResult) -> Option<LinePlot> {
    let pts: Vec<(f64, f64, f64, f64)> = m
        .incident
        .iter()
        .filter_map(|o| Some((o.theta_deg, o.albedo?, o.mean_weight?, o.standard_error?)))
        .collect();
    if pts.is_empty() {
        return None;
    }
    let mut p = LinePlot::new(
        format!("white furnace: {}", m.name),
        "theta_i (degrees; above 90: from below)",
        "albedo",
    );
    p.size = (720, 420);
    p.series.push(Series {
        label: "cubature of eval |cos|".into(),
        points: pts.iter().map(|q| (q.0, q.1)).collect(),
        y_err: None,
        style: SeriesStyle::Line,
    });
    p.series.push(Series {
        label: "mean weight +- 2 SE".into(),
        points: pts.iter().map(|q| (q.0, q.2)).collect(),
        y_err: Some(pts.iter().map(|q| 2.0 * q.3).collect()),
        style: SeriesStyle::Points,
    });
    Some(p)
}

fn p3(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.3}"))
}

fn f6(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.6}"))
}

/// A check's cell: pass, FAIL (the first failing check), or `-` (not reached).
fn check_cell(failed: Option<&str>, check: &str) -> &'static str {
    match failed {
        None => "ok",
        Some(f) if f == check => "**FAIL**",
        Some(f) => {
            let fi = CHECKS.iter().position(|c| *c == f).unwrap_or(CHECKS.len());
            let ci = CHECKS.iter().position(|c| *c == check).unwrap_or(0);
            if ci < fi { "ok" } else { "-" }
        }
    }
}

/// `summary.md`.
pub fn summary(spec: &Spec, r: &BsdfResult, plots: bool) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# BSDF gate\n\nEvery shipped BSDF at its sweep of incident directions and every planted bug, through `check::bsdf::test_bsdf_at`. {} returned samples per direction in the chi-square test{}, {} through the pointwise checks; seed {}. {} statistical tests over the correct models at alpha = {:.3e} each (Sidak), family-wise false-alarm rate {}.\n\n**Verdict: {}**\n",
        spec.samples,
        spec.transmission_samples.map_or(String::new(), |t| format!(
            " ({t} for models with transmission)"
        )),
        spec.checks,
        spec.seed,
        r.tests,
        r.alpha_per_test,
        r.family_alpha,
        if r.passed { "PASS" } else { "FAIL" }
    );
    s.push_str("## Verdicts\n\n| model | planted | expected check | rejected by | verdict |\n|---|---|---|---|---|\n");
    for m in &r.models {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} |",
            m.name,
            if m.planted { "yes" } else { "" },
            m.expected_check.as_deref().unwrap_or("-"),
            m.check.as_deref().unwrap_or("(accepted)"),
            if m.pass { "pass" } else { "**FAIL**" }
        );
    }
    s.push_str("\n## Consistency table\n\nPer model and incident direction: each check's status (ok, **FAIL** for the first failing check, - not reached), the p-values of the three statistical tests (returned fraction, chi-square, furnace mean weight), the pdf's integral and the albedo (cubature) with the mean weight.\n\n| model | theta_i |");
    for c in CHECKS {
        let _ = write!(s, " {c} |");
    }
    s.push_str(
        " p fraction | p chi2 | p furnace | pdf integral | albedo | mean weight (SE) |\n|---|---|",
    );
    for _ in CHECKS {
        s.push_str("---|");
    }
    s.push_str("---|---|---|---|---|---|\n");
    for m in &r.models {
        for o in &m.incident {
            let _ = write!(s, "| `{}` | {:.0} |", m.id, o.theta_deg);
            for c in CHECKS {
                let _ = write!(s, " {} |", check_cell(o.check.as_deref(), c));
            }
            let _ = writeln!(
                s,
                " {} | {} | {} | {} | {} | {} |",
                p3(o.p_fraction),
                p3(o.p_chi2),
                p3(o.p_furnace),
                f6(o.pdf_integral),
                f6(o.albedo),
                match (o.mean_weight, o.standard_error) {
                    (Some(w), Some(e)) => format!("{w:.6} ({e:.1e})"),
                    _ => "-".into(),
                }
            );
        }
    }
    s.push_str("\n## Reasons of the planted bugs\n\n");
    for m in r.models.iter().filter(|m| m.planted) {
        let _ = writeln!(
            s,
            "- `{}` ({}): {}",
            m.id,
            m.defect.as_deref().unwrap_or(""),
            m.reason
        );
    }
    if let Some(d) = &r.detection {
        s.push_str("\n## Detection N\n\nThe smallest N of the ladder (samples = checks = N per direction) at which every seed rejects the bug for its expected check; per rung, seeds rejecting it for that check / at all.\n\n| planted bug | expected check | rungs | detection N |\n|---|---|---|---|\n");
        for x in d {
            let rungs: Vec<String> = x
                .rungs
                .iter()
                .map(|(n, a, b)| format!("N = {n}: {a}/{b}"))
                .collect();
            let _ = writeln!(
                s,
                "| `{}` | {} | {} | {} |",
                x.id,
                x.expected_check.as_deref().unwrap_or("-"),
                rungs.join(", "),
                x.detection_n
                    .map_or("not within the ladder".into(), |n| n.to_string())
            );
        }
    }
    if plots {
        s.push_str("\n## White furnace\n\nAlbedo against theta_i: the exact cubature of `eval |cos theta_o|` (line) and the mean weight of the checked samples with 2-standard-error bars.\n\n");
        for (i, m) in r.models.iter().enumerate() {
            if m.incident.iter().any(|o| o.albedo.is_some()) {
                let _ = writeln!(s, "![{}]({})\n", m.name, furnace_name(i, &m.id));
            }
        }
        s.push_str("\n## Heat maps\n\nPer model and direction: observed counts | expected counts (exact cell integrals of pdf / A) | (O - E)/sqrt(E) (blue below, red above, saturating at 4); panels are (phi, z = cos theta_o).\n\n");
        for (i, m) in r.models.iter().enumerate() {
            for (k, o) in m.incident.iter().enumerate() {
                if m.histograms.get(k).is_some_and(Option::is_some) {
                    let _ = writeln!(
                        s,
                        "`{}` at theta_i = {:.0}:\n\n![{} at {:.0}]({})\n",
                        m.name,
                        o.theta_deg,
                        m.id,
                        o.theta_deg,
                        heatmap_name(i, &m.id, k)
                    );
                }
            }
        }
    }
    s
}
