//! Files of the chi-square false-alarm and power studies.

use super::power::GATE_SEEDS;
use super::{
    FalseAlarmResult, FalseAlarmSpec, GATE_POWER, POWER_CONFIDENCE, PowerResult, PowerSpec,
};
use crate::output::plot::{LinePlot, Series, SeriesStyle};
use crate::output::{Envelope, OutputError, write_json, write_text};
use std::path::Path;

/// Write the false-alarm study: `result.json` and `summary.md`.
pub fn write_false_alarm(
    dir: &Path,
    spec: &FalseAlarmSpec,
    r: &FalseAlarmResult,
) -> Result<(), OutputError> {
    write_json(
        &dir.join("result.json"),
        &Envelope::new("chi2_false_alarm", spec.seed, spec, r),
    )?;
    let mut md = format!(
        "# Chi-square false alarms\n\n{} correct warps x {} seeds, {} samples each, alpha = {} per test.\n\n",
        r.cases.len(),
        spec.seeds,
        spec.samples,
        r.alpha,
    );
    let verdict = match (r.consistent, r.one_sided) {
        (true, false) => "consistent with alpha",
        (false, false) => "NOT consistent with alpha",
        (true, true) => "not above alpha",
        (false, true) => "ABOVE alpha",
    };
    md.push_str(&format!(
        "Rejected {} of {} tests: rate {:.4}, 99 % Clopper-Pearson interval [{:.4}, {:.4}] -> {verdict}.\n",
        r.rejections, r.tests, r.rate, r.interval_99[0], r.interval_99[1],
    ));
    if r.one_sided {
        md.push_str(
            "Each test's p-value is Bonferroni's over its two resolutions (the resolution rule): at most alpha under the null, conservative, so the rate is checked one-sided and the uniformity checks take each resolution's p-values.\n",
        );
    }
    md.push_str(&format!(
        "KS distance of all p-values from uniform: {:.4} (1 % critical value {:.4}).\n",
        r.ks_distance, r.ks_critical_99
    ));
    if let Some(ks) = r.coarse_ks_distance {
        md.push_str(&format!(
            "KS distance of all coarse p-values from uniform: {ks:.4} (the same critical value).\n"
        ));
    }
    let (statistics, count) = if r.one_sided {
        (
            "the Anderson-Darling statistics of its fine and of its coarse p-values",
            "three",
        )
    } else {
        ("the Anderson-Darling statistic of its p-values", "two")
    };
    let checks = format!(
        "{statistics}, each at level {:.2e} (1 % family-wise: Sidak over the warps, Bonferroni over the {count} checks)",
        r.per_warp_level
    );
    md.push_str(&format!(
        "\nPer warp (so one warp with an inflated rate cannot hide in the pool): its rejection count against Binomial({}, {}) (flagged from {} rejections) and {checks}. With {} seeds a warp whose false-alarm rate is {} is flagged with probability 0.9. {}\n\n",
        spec.seeds,
        r.alpha,
        r.flagged_from,
        spec.seeds,
        r.detectable_inflation_90
            .map_or("more than 100x alpha".into(), |x| format!(
                "{x:.1}x alpha or more"
            )),
        if r.flagged.is_empty() {
            "No warp is flagged.".to_string()
        } else {
            format!("Flagged: {}.", r.flagged.join("; "))
        }
    ));
    if r.one_sided {
        md.push_str("| warp | rejections | P(X >= rejections) | KS | Anderson-Darling A^2 (p) | coarse A^2 (p) |\n|---|---|---|---|---|---|\n");
    } else {
        md.push_str("| warp | rejections | P(X >= rejections) | KS | Anderson-Darling A^2 (p) |\n|---|---|---|---|---|\n");
    }
    for c in &r.cases {
        md.push_str(&format!(
            "| {} | {} / {} | {:.3} | {:.3} | {:.3} ({:.3}) |",
            c.name, c.rejections, c.tests, c.p_inflation, c.ks_distance, c.ad_statistic, c.ad_p
        ));
        if let Some([a, p]) = c.coarse_ad {
            md.push_str(&format!(" {a:.3} ({p:.3}) |"));
        }
        md.push('\n');
    }
    write_text(&dir.join("summary.md"), &md)
}

/// Write the power study: `result.json`, `summary.md` (the detection table) and `power.png`.
pub fn write_power(dir: &Path, spec: &PowerSpec, r: &PowerResult) -> Result<(), OutputError> {
    write_json(
        &dir.join("result.json"),
        &Envelope::new("chi2_power", spec.seed, spec, r),
    )?;
    let mut md = format!(
        "# Chi-square power against the planted bugs\n\n{} seeds per point, alpha = {:.4e} per test. \
         Each cell: detections / seeds (one-sided {:.0} % Clopper-Pearson lower bound on the power). \
         `gate at`: the smallest N whose bound is at least {GATE_POWER} (needs >= {GATE_SEEDS} seeds); \
         `gate N`: the N the gate tests a subtle bug with.\n\n| bug | ",
        spec.seeds,
        r.alpha,
        100.0 * POWER_CONFIDENCE
    );
    for n in &spec.samples {
        md.push_str(&format!("N = {n} | "));
    }
    md.push_str("certain at | gate at | gate N |\n|---|");
    for _ in &spec.samples {
        md.push_str("---|");
    }
    md.push_str("---|---|---|\n");
    let or_dash = |n: Option<u64>, none: &str| n.map_or(none.to_string(), |n| n.to_string());
    for c in &r.cases {
        md.push_str(&format!("| {} | ", c.name));
        for p in &c.points {
            md.push_str(&format!(
                "{}/{} ({:.3}) | ",
                p.detections, p.seeds, p.power_lower
            ));
        }
        md.push_str(&format!(
            "{} | {} | {} |\n",
            or_dash(c.certain_at, "> ladder"),
            or_dash(c.gate_at, "-"),
            or_dash(c.gate_samples, "-")
        ));
    }
    let short: Vec<String> = r.cases.iter().filter_map(|c| c.gate_shortfall()).collect();
    if !short.is_empty() {
        md.push_str(&format!("\n**Gate N not backed:** {}\n", short.join("; ")));
    }
    write_text(&dir.join("summary.md"), &md)?;
    let mut plot = LinePlot::new(
        "Detection rate of planted bugs",
        "samples N",
        "fraction of seeds rejected",
    );
    plot.log_x = true;
    for c in &r.cases {
        plot.series.push(Series {
            label: c.name.trim_start_matches("planted_").to_string(),
            points: c
                .points
                .iter()
                .map(|p| (p.samples as f64, p.detections as f64 / p.seeds as f64))
                .collect(),
            y_err: None,
            style: SeriesStyle::Line,
        });
    }
    plot.size = (1000, 640);
    plot.write_png(&dir.join("power.png"))
}
