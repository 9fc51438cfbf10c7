//! The Markdown summary of a point-set result (`README.md` beside `result.json`): gates, the
//! discrepancy table, slopes, stratification, net quality, worst projections and the lecture figures.

use super::result::{NetRow, PointsetsResult, StratRow};
use super::spec::PointsetsSpec;
use std::fmt::Write;

fn fmt(v: f64) -> String {
    format!("{v:.4e}")
}

// Writing into a String cannot fail, hence the ignored `fmt::Result`s below.

/// The Markdown summary of a result (tables and links to the plots).
pub fn summary_markdown(spec: &PointsetsSpec, r: &PointsetsResult) -> String {
    let mut s = String::new();
    gates(&mut s, spec, r);
    discrepancy_table(&mut s, spec, r);
    convergence(&mut s, spec, r);
    stratification(&mut s, r);
    nets(&mut s, spec, r);
    projections(&mut s, spec, r);
    lecture(&mut s, r);
    s
}

fn gates(s: &mut String, spec: &PointsetsSpec, r: &PointsetsResult) {
    let _ = writeln!(s, "# Point sets\n");
    let _ = writeln!(
        s,
        "seed {}, n = {} points in 2D, {} replicates. Written by `mcverify pointsets`; every number is in \
         `result.json`.\n",
        spec.seed, spec.n, spec.replicates
    );
    let _ = writeln!(s, "## Gates\n");
    for g in &r.gates {
        let _ = writeln!(
            s,
            "- **{}** {}: {}",
            if g.pass { "PASS" } else { "FAIL" },
            g.name,
            g.detail
        );
    }
}

fn discrepancy_table(s: &mut String, spec: &PointsetsSpec, r: &PointsetsResult) {
    let _ = writeln!(
        s,
        "\n## Discrepancy (mean ± sd over replicates)\n\nL2-star is the discrepancy; CD, WD, MD are squared \
         (SciPy's conventions). Lower is better.\n"
    );
    let _ = write!(s, "| sampler |");
    for m in &spec.methods {
        let _ = write!(s, " {} |", m.label());
    }
    let _ = writeln!(s, " low-freq power | peak power (k) |");
    let _ = writeln!(s, "|---|{}---|---|", "---|".repeat(spec.methods.len()));
    for x in &r.samplers {
        let _ = write!(s, "| {} |", x.id);
        for m in &spec.methods {
            let v = x.discrepancy[m.name()];
            let _ = write!(s, " {} ± {:.1e} |", fmt(v.mean), v.sd);
        }
        let _ = writeln!(
            s,
            " {:.3} | {:.1} ({},{}) |",
            x.low_frequency_power, x.peak_power.0, x.peak_power.1, x.peak_power.2
        );
    }
    let _ = writeln!(
        s,
        "\nLow-frequency power: mean periodogram over 0 < |k| <= 8 (1 for independent points). \
         ![scatter](scatter_all.png)\n\n![radial](radial_spectra.png)\n\n![radial qmc](radial_spectra_qmc.png)\n"
    );
    for x in &r.samplers {
        let _ = write!(s, "[{}](spectrum_{}.png) ", x.id, x.id);
    }
}

fn convergence(s: &mut String, spec: &PointsetsSpec, r: &PointsetsResult) {
    let _ = writeln!(
        s,
        "\n\n## Discrepancy vs n\n\n![convergence](discrepancy_convergence.png)\n\n![convergence qmc](discrepancy_convergence_qmc.png)\n"
    );
    let _ = writeln!(
        s,
        "| sampler | slope of log {} vs log n |\n|---|---|",
        spec.convergence.method.label()
    );
    for c in &r.convergence {
        let _ = writeln!(s, "| {} | {:.3} |", c.sampler, c.slope);
    }
}

fn stratification(s: &mut String, r: &PointsetsResult) {
    let _ = writeln!(
        s,
        "\n## Stratification\n\nExact box counts (every row of `result.json` names the boxes and the \
         min/max count). Guaranteed properties must all hold; contrasts show what a sampler does not \
         guarantee.\n\n| sampler | guaranteed checks | passed | contrasts (not guaranteed), replicate 0 |\n|---|---|---|---|"
    );
    let mut ids: Vec<&str> = r
        .stratification
        .iter()
        .map(|x| x.sampler.as_str())
        .collect();
    ids.dedup();
    for id in ids {
        let rows: Vec<&StratRow> = r
            .stratification
            .iter()
            .filter(|x| x.sampler == id)
            .collect();
        let _ = writeln!(s, "{}", strat_line(id, &rows));
    }
}

/// One sampler's row of the stratification table.
fn strat_line(id: &str, rows: &[&StratRow]) -> String {
    let guaranteed: Vec<&&StratRow> = rows.iter().filter(|x| x.guaranteed).collect();
    let contrasts: Vec<String> = rows
        .iter()
        .filter(|x| !x.guaranteed && x.replicate == 0)
        .map(|x| {
            format!(
                "{}: {}",
                x.property,
                if x.result.pass { "holds" } else { "fails" }
            )
        })
        .collect();
    let what = guaranteed
        .first()
        .map(|x| x.property.clone())
        .unwrap_or_default();
    format!(
        "| {id} | {} (e.g. {what}) | {} | {} |",
        guaranteed.len(),
        guaranteed.iter().filter(|x| x.result.pass).count(),
        if contrasts.is_empty() {
            "-".to_string()
        } else {
            contrasts.join("; ")
        }
    )
}

/// A row's t-values: one number when every replicate agrees, else the range; Sobol's matrices'
/// value after a slash.
fn t_cell(r: &NetRow) -> String {
    let (lo, hi) = (
        r.t.iter().min().copied().unwrap_or(0),
        r.t.iter().max().copied().unwrap_or(0),
    );
    let counted = if lo == hi {
        lo.to_string()
    } else {
        format!("{lo}-{hi}")
    };
    match r.t_matrices {
        Some(tm) => format!("{counted} / {tm}"),
        None => counted,
    }
}

fn nets(s: &mut String, spec: &PointsetsSpec, r: &PointsetsResult) {
    let ms = &spec.nets.ms;
    if ms.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n## Net quality (dims 0-1, n = 2^m, {} replicates)\n\nt: the smallest t such that the set is a \
         (t, m, 2)-net in base 2 (every elementary interval of area 2^(t-m) holds 2^t points; 0 is \
         optimal), counted exactly; for Sobol `counted / from the generator matrices`. D*: the exact \
         star discrepancy (open and closed anchored boxes, mean over replicates) for n <= {}.\n",
        spec.nets.replicates, spec.nets.star_max_n
    );
    let _ = write!(s, "| sampler |");
    for m in ms {
        let _ = write!(s, " t, m={m} |");
    }
    let stars: Vec<u32> = ms
        .iter()
        .copied()
        .filter(|&m| 1u64 << m <= spec.nets.star_max_n)
        .collect();
    for m in &stars {
        let _ = write!(s, " D*, n={} |", 1u64 << m);
    }
    let _ = writeln!(s, "\n|---|{}", "---|".repeat(ms.len() + stars.len()));
    let mut ids: Vec<&str> = r.nets.iter().map(|x| x.sampler.as_str()).collect();
    ids.dedup();
    for id in ids {
        let rows: Vec<&NetRow> = r.nets.iter().filter(|x| x.sampler == id).collect();
        let _ = write!(s, "| {id} |");
        for row in &rows {
            let _ = write!(s, " {} |", t_cell(row));
        }
        for row in rows.iter().filter(|x| x.star_discrepancy.is_some()) {
            let _ = write!(
                s,
                " {} |",
                row.star_discrepancy.map_or("-".into(), |v| fmt(v.mean))
            );
        }
        let _ = writeln!(s);
    }
}

fn projections(s: &mut String, spec: &PointsetsSpec, r: &PointsetsResult) {
    let _ = writeln!(
        s,
        "\n## Worst 2D projection ({} dims, n = {}, {})\n\nLargest t: the pair with the largest t-value as a \
         (t, m, 2)-net (n = 2^m), counted; for Sobol also from the generator matrices.\n\n\
         | sampler | worst pair | value | median pair | largest t (pair) |\n|---|---|---|---|---|",
        spec.projections.dims,
        spec.projections.n,
        spec.projections.method.label()
    );
    for p in &r.projections {
        let t = match (p.t_worst, p.t_worst_matrices) {
            (Some(c), Some(m)) => format!(
                "{} ({}, {}); matrices {} ({}, {})",
                c.t, c.a, c.b, m.t, m.a, m.b
            ),
            (Some(c), None) => format!("{} ({}, {})", c.t, c.a, c.b),
            _ => "-".into(),
        };
        let _ = writeln!(
            s,
            "| {} | ({}, {}) | {} | {} | {t} |",
            p.sampler,
            p.worst.a,
            p.worst.b,
            fmt(p.worst.value),
            fmt(p.median)
        );
    }
    let _ = writeln!(s, "\n![worst](worst_projections.png)\n");
}

fn lecture(s: &mut String, r: &PointsetsResult) {
    let lec = &r.lecture;
    let _ = writeln!(
        s,
        "## Lecture figures\n\n![rng vs halton](lecture_rng_vs_halton23.png)\n"
    );
    let _ = writeln!(
        s,
        "| set | CD^2 | L2-star | peak power 0<\\|k\\|<=16 |\n|---|---|---|---|"
    );
    for p in lec.rng_vs_halton23.iter().chain(&lec.halton_high_pair) {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.1} |",
            p.label,
            fmt(p.cd),
            fmt(p.l2_star),
            p.peak_power
        );
    }
    let _ = writeln!(
        s,
        "\n![halton high pair](lecture_halton_{}_{}.png)\n\nThe plain pair of bases {} and {} is {:.1}x worse \
         (CD) than the digit-permuted one: its points lie on a few lines.",
        lec.bases[0], lec.bases[1], lec.bases[0], lec.bases[1], lec.artefact_ratio
    );
}
