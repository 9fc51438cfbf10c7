//! Files of a convergence study: `result.json`, one log-log RMSE plot per integrand (one line per
//! sampler with error bars, theory slopes as dashed guides), and `summary.md` with the table of
//! rates and of variance-reduction factors.

use super::{ConvergenceResult, Integrand, Spec, StudySampler};
use crate::output::plot::{LinePlot, Series as PlotSeries, SeriesStyle};
use crate::output::{Envelope, OutputError, write_json, write_text};
use std::collections::BTreeMap;
use std::path::Path;

/// One sampler's line on a plot: label, (N, RMSE) points, error bars.
type SamplerLine = (String, Vec<(f64, f64)>, Vec<f64>);

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// The distinct values of `items`, in first-seen order.
fn first_seen<'a>(items: impl Iterator<Item = &'a String>) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for s in items {
        if !v.contains(s) {
            v.push(s.clone());
        }
    }
    v
}

/// Write the study's files under `dir`.
pub fn write(
    dir: &Path,
    spec: &Spec,
    r: &ConvergenceResult,
    plots: bool,
) -> Result<(), OutputError> {
    write_json(
        &dir.join("result.json"),
        &Envelope::new("convergence", spec.seed, spec, r),
    )?;
    let integrands = first_seen(r.records.iter().map(|x| &x.integrand));
    if plots {
        for f in &integrands {
            rmse_plot(spec, r, f).write_png(&dir.join(format!("rmse_{}.png", slug(f))))?;
        }
    }
    write_text(&dir.join("summary.md"), &summary(spec, r, &integrands))
}

/// The log-log plot of RMSE against N on integrand `f`: one line per sampler (labelled with its
/// fitted slope) and the N^-1/2, N^-1 and N^-3/2 guides.
fn rmse_plot(spec: &Spec, r: &ConvergenceResult, f: &str) -> LinePlot {
    let m = spec.replicates as f64;
    let mut plot = LinePlot::new(
        format!("RMSE vs N: {f}"),
        "N (samples per estimate)",
        "RMSE",
    );
    plot.log_x = true;
    plot.log_y = true;
    plot.size = (900, 620);
    let mut by_sampler: BTreeMap<usize, SamplerLine> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for rec in r.records.iter().filter(|x| x.integrand == f) {
        if !order.contains(&rec.sampler) {
            order.push(rec.sampler.clone());
        }
        let i = order
            .iter()
            .position(|s| s == &rec.sampler)
            .expect("pushed");
        let e = by_sampler
            .entry(i)
            .or_insert_with(|| (rec.sampler.clone(), Vec::new(), Vec::new()));
        e.1.push((rec.n as f64, rec.rmse));
        // Standard error of the RMSE from that of the MSE: sd(e^2) / (2 RMSE sqrt(M)),
        // approximated with the normal-theory sd(e^2) ~ sqrt(2) MSE.
        e.2.push(rec.rmse / (2.0 * m).sqrt());
    }
    let (mut nmin, mut nmax, mut top) = (f64::INFINITY, 0.0f64, 0.0f64);
    for (_, (label, pts, err)) in by_sampler {
        for p in &pts {
            nmin = nmin.min(p.0);
            nmax = nmax.max(p.0);
            top = top.max(p.1);
        }
        let slope = r
            .series
            .iter()
            .find(|s| s.sampler == label && s.integrand == f)
            .and_then(|s| s.slope);
        plot.series.push(PlotSeries {
            label: match slope {
                Some(s) => format!("{label} ({s:.2})"),
                None => label,
            },
            points: pts,
            y_err: Some(err),
            style: SeriesStyle::Line,
        });
    }
    for (g, name) in [(-0.5, "N^-1/2"), (-1.0, "N^-1"), (-1.5, "N^-3/2")] {
        plot.series.push(PlotSeries {
            label: name.into(),
            points: vec![(nmin, top), (nmax, top * (nmax / nmin).powf(g))],
            y_err: None,
            style: SeriesStyle::Guide,
        });
    }
    plot
}

/// `summary.md`: the verdict, the slope table, the variance reductions, the per-sample
/// variances, the exact checks and the failures.
fn summary(spec: &Spec, r: &ConvergenceResult, integrands: &[String]) -> String {
    let mut md = format!(
        "# Convergence study\n\n{} replicates per point, N in {:?}, fits over N >= {} (Sobol and PMJ02: powers of two only), 99 % bootstrap intervals of the slopes ({} resamples of the replicates, drawn jointly across N; conditional on this N ladder); a slope passes when the estimate lies in its band and its interval overlaps the band. Verdict: **{}**.\n\n",
        spec.replicates,
        spec.n,
        spec.fit_min_n,
        spec.bootstrap,
        if r.passed { "PASS" } else { "FAIL" }
    );
    slope_table(&mut md, r);
    unheld_section(&mut md, spec, r);
    reduction_table(&mut md, spec, r, integrands);
    scramble_section(&mut md, r);
    if !r.variance_per_sample.is_empty() {
        md.push_str("\n## Variance per sample of each estimator (independent sampler)\n\n| integrand / estimator | variance per sample |\n|---|---|\n");
        for v in &r.variance_per_sample {
            md.push_str(&format!(
                "| {} | {:.6e} |\n",
                v.integrand, v.variance_per_sample
            ));
        }
    }
    exact_section(&mut md, r);
    if !r.failures.is_empty() {
        md.push_str("\n## Failures\n\n");
        for f in &r.failures {
            md.push_str(&format!("- {f}\n"));
        }
    }
    md
}

fn slope_table(md: &mut String, r: &ConvergenceResult) {
    md.push_str("## Fitted RMSE slopes\n\n| sampler | integrand | slope | 99 % interval | expected | band | bias p | verdict |\n|---|---|---|---|---|---|---|---|\n");
    for s in &r.series {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.3} | {} |\n",
            s.sampler,
            s.integrand,
            s.slope.map_or("-".into(), |v| format!("{v:.3}")),
            s.slope_interval
                .map_or("-".into(), |[a, b]| format!("[{a:.3}, {b:.3}]")),
            s.expected.map_or("-".into(), |v| format!("{v}")),
            s.band.map_or("-".into(), |[a, b]| format!("[{a}, {b}]")),
            s.bias_p,
            if s.slope_ok && s.bias_ok && s.replicates_differ {
                "ok"
            } else {
                "FAIL"
            }
        ));
    }
}

/// The series measured but not held to a rate, with the reason theory gives none (so a missing
/// band reads as a finding, not as an omission).
fn unheld_section(md: &mut String, spec: &Spec, r: &ConvergenceResult) {
    let samplers: Vec<StudySampler> = spec.samplers.iter().map(StudySampler::from_entry).collect();
    let mut lines = Vec::new();
    for s in r.series.iter().filter(|s| s.band.is_none()) {
        let (Some(kind), Some(f)) = (
            samplers.iter().find(|x| x.id == s.sampler).map(|x| x.kind),
            Integrand::parse(&s.integrand),
        ) else {
            continue;
        };
        if let Some(why) = super::theory::no_rate_reason(&kind, &f) {
            lines.push(format!(
                "- {} on {}: slope {} (interval {}): {why}.\n",
                s.sampler,
                s.integrand,
                s.slope.map_or("-".into(), |v| format!("{v:.3}")),
                s.slope_interval
                    .map_or("-".into(), |[a, b]| format!("[{a:.3}, {b:.3}]")),
            ));
        }
    }
    if !lines.is_empty() {
        md.push_str("\n## Measured, not held to a rate\n\n");
        md.extend(lines);
    }
}

/// The MSE ratios to the independent sampler at the largest N, integrands x samplers.
/// Owen against XOR scrambling at the largest N (see `scrambles`): measured, not held.
fn scramble_section(md: &mut String, r: &ConvergenceResult) {
    if r.scrambles.is_empty() {
        return;
    }
    md.push_str("\n## Owen vs XOR scrambling of Sobol at fixed N (variance-ratio F test, reported, not held)\n\n| integrand | N | MSE Owen | MSE XOR | XOR / Owen | p (two-sided) | lower at this N | exact Owen | exact XOR |\n|---|---|---|---|---|---|---|---|---|\n");
    let exact = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.3e}"));
    for c in &r.scrambles {
        md.push_str(&format!(
            "| {} ({}D) | {} | {:.3e} | {:.3e} | {:.3} | {:.2e} | {} | {} | {} |\n",
            c.integrand,
            c.dims,
            c.n,
            c.mse_owen,
            c.mse_xor,
            c.ratio,
            c.p_value,
            c.lower
                .clone()
                .unwrap_or_else(|| format!("not told apart at {:.1e}", c.alpha)),
            exact(c.exact_owen),
            exact(c.exact_xor),
        ));
    }
    if r.scrambles.iter().any(|c| c.exact_owen.is_some()) {
        md.push_str(&format!("\n{}\n", super::scrambles::FINDING));
    }
}

fn reduction_table(md: &mut String, spec: &Spec, r: &ConvergenceResult, integrands: &[String]) {
    md.push_str("\n## Variance reduction at the largest N (MSE of independent / MSE of sampler)\n\n| integrand |");
    let samplers = first_seen(r.series.iter().map(|s| &s.sampler));
    for s in &samplers {
        md.push_str(&format!(" {s} |"));
    }
    md.push_str("\n|---|");
    for _ in &samplers {
        md.push_str("---|");
    }
    md.push('\n');
    let nmax = spec.n.iter().copied().max().unwrap_or(0);
    for f in integrands {
        md.push_str(&format!("| {f} |"));
        for s in &samplers {
            let v = r
                .records
                .iter()
                .find(|x| &x.sampler == s && &x.integrand == f && x.n == nmax)
                .and_then(|x| x.mse_ratio_to_independent);
            md.push_str(&format!(
                " {} |",
                v.map_or("-".into(), |v| format!("{v:.3e}"))
            ));
        }
        md.push('\n');
    }
}

fn exact_section(md: &mut String, r: &ConvergenceResult) {
    if r.exact_checks.is_empty() {
        return;
    }
    md.push_str(
        "\n## Exact check: independent sampler on indicators, RMSE sqrt(N) vs sqrt(p(1-p))\n\n",
    );
    for c in &r.exact_checks {
        md.push_str(&format!(
            "- {} (p = {:.5}): expected {:.5}; measured ",
            c.integrand, c.p, c.expected
        ));
        let m: Vec<String> = c
            .measured
            .iter()
            .map(|(n, v)| format!("{v:.4} at N = {n}"))
            .collect();
        md.push_str(&m.join(", "));
        md.push_str(&format!(
            "; pooled z = {:.2} ({})\n",
            c.z,
            if c.ok { "ok" } else { "FAIL" }
        ));
    }
}
