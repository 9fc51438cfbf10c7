//! `reports/index.html`: the page a newcomer opens. A static file (no scripts, no network) with
//! the summary table of every verdict, the lecture's figures from the live runs beside the numbers
//! that explain them, then every experiment's plots and tables, each linked to its JSON.
//!
//! The page is built from the files the experiments wrote (their `result.json` and images), so it
//! never recomputes or restates a number differently from the JSON.

use crate::output::{OutputError, html, write_text};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// One experiment of the report.
#[derive(Debug, Clone)]
pub struct Row {
    /// Its directory under the report root.
    pub dir: String,
    /// The spec file it ran.
    pub spec: String,
    /// The spec's kind.
    pub kind: String,
    /// Whether its gate (if any) passed.
    pub passed: bool,
    /// One-line summary.
    pub summary: String,
}

/// Escape text for HTML (kept here for the writers that call it by this path).
pub use crate::output::html::esc;

fn read_json(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

fn num(v: &Value, pointer: &str) -> Option<f64> {
    v.pointer(pointer)?.as_f64()
}

fn f4(x: Option<f64>) -> String {
    x.map_or("n/a".into(), |x| format!("{x:.4}"))
}

fn e3(x: Option<f64>) -> String {
    x.map_or("n/a".into(), |x| format!("{x:.3e}"))
}

/// RMSE of the render curve `strategy` (first sampler) at the largest spp <= `spp`.
fn rmse_at(result: &Value, strategy: &str, spp: u64) -> Option<(u64, f64)> {
    let curve = result
        .pointer("/result/curves")?
        .as_array()?
        .iter()
        .find(|c| c["strategy"] == strategy)?;
    curve["points"]
        .as_array()?
        .iter()
        .filter_map(|p| Some((p["spp"].as_u64()?, p["rmse"].as_f64()?)))
        .filter(|&(s, _)| s <= spp)
        .max_by_key(|&(s, _)| s)
}

/// Append the figure `img` (relative to `root`) when the experiment that makes it was run.
fn figure(out: &mut String, root: &Path, img: &str, title: &str, text: &str) {
    if root.join(img).exists() {
        out.push_str(&html::figure(img, title, text));
    }
}

/// The lecture's figures, each beside its number, from whichever reports exist.
fn lecture_section(root: &Path) -> String {
    let mut s = String::from(
        "<h2 id=lecture-figures>The lecture's figures, from live runs</h2>\n<p>Each picture of <i>Monte Carlo Integration II</i>, made by this code, with the number that explains it.</p>\n",
    );
    if let Some(l) = read_json(&root.join("lecture/result.json")) {
        warp_figures(&mut s, root, &l);
    }
    if let Some(r) = read_json(&root.join("render-ao-detail/result.json")) {
        ao_figure(&mut s, root, &r);
    }
    if let Some(r) = read_json(&root.join("render-small-light/result.json")) {
        small_light_figure(&mut s, root, &r);
    }
    if let Some(p) = read_json(&root.join("pointsets/result.json")) {
        pointset_figures(&mut s, root, &p);
    }
    s
}

/// The `lecture` experiment's part: disk and polar warps, rejection, hemisphere warps.
fn warp_figures(s: &mut String, root: &Path, l: &Value) {
    let inner = |i: usize| num(l, &format!("/result/disks/{i}/inner_fraction/measured"));
    figure(
        s,
        root,
        "lecture/disk_warps.png",
        "Naive polar vs sqrt polar vs concentric disk samples",
        &format!(
            "Fraction of samples inside r &lt; 1/2 (a quarter of the area): naive polar {}, sqrt polar {}, concentric {}. The naive map clumps at the centre.",
            f4(inner(0)),
            f4(inner(1)),
            f4(inner(2))
        ),
    );
    figure(
        s,
        root,
        "lecture/polar_histogram.png",
        "Histogram of polar-transformed samples against the PDF through the Jacobian (log colour)",
        &format!(
            "{} naive polar samples (left) against 1/(2&pi;r) from |J| = 2&pi;r (right). Chi-square p-value against the Jacobian density {}; against the uniform claim 1/&pi; {}.",
            num(l, "/result/polar_histogram/samples").unwrap_or(0.0),
            e3(num(l, "/result/polar_histogram/p_value_jacobian")),
            e3(num(l, "/result/polar_histogram/p_value_uniform_claim"))
        ),
    );
    let _ = writeln!(
        s,
        "<p><b>Rejection sampling from the square.</b> Acceptance rate {} (99 % interval [{}, {}]) against &pi;/4 = 0.7854; {} uniforms per sample against 8/&pi; = 2.5465.</p>",
        f4(num(l, "/result/rejection/acceptance/measured")),
        f4(num(l, "/result/rejection/acceptance/interval_99/0")),
        f4(num(l, "/result/rejection/acceptance/interval_99/1")),
        f4(num(l, "/result/rejection/uniforms_per_sample")),
    );
    figure(
        s,
        root,
        "lecture/hemisphere_warps.png",
        "Uniform vs cosine-weighted hemisphere samples (seen from above)",
        &format!(
            "Mean cos &theta;: uniform {} (theory 1/2), cosine-weighted {} (theory 2/3).",
            f4(num(l, "/result/hemispheres/0/mean_cos/0")),
            f4(num(l, "/result/hemispheres/1/mean_cos/0"))
        ),
    );
}

/// The ambient-occlusion grid with its cosine-vs-uniform variance ratio.
fn ao_figure(s: &mut String, root: &Path, r: &Value) {
    let (c, u) = (rmse_at(r, "ao-cosine", 128), rmse_at(r, "ao-uniform", 128));
    let text = match (c, u) {
        (Some((spp, c)), Some((_, u))) => format!(
            "RMSE at {spp} spp: cosine-weighted {c:.4}, uniform {u:.4}: importance sampling the cosine cuts the variance {:.2}x.",
            (u / c).powi(2)
        ),
        _ => String::new(),
    };
    figure(
        s,
        root,
        "render-ao-detail/grid.png",
        "Ambient occlusion, cosine-weighted vs uniform directions (100 spp)",
        &text,
    );
}

/// The small-light grid with its light-vs-hemisphere variance ratio.
fn small_light_figure(s: &mut String, root: &Path, r: &Value) {
    let (l, u) = (
        rmse_at(r, "direct-light", 128),
        rmse_at(r, "direct-uniform", 128),
    );
    let text = match (l, u) {
        (Some((spp, l)), Some((_, u))) => format!(
            "RMSE at {spp} spp: light-source sampling {l:.4}, uniform hemisphere {u:.4} ({:.0}x the variance).",
            (u / l).powi(2)
        ),
        _ => String::new(),
    };
    figure(
        s,
        root,
        "render-small-light/grid.png",
        "100 samples per pixel: hemisphere vs light-source sampling",
        &text,
    );
}

/// The two point-set pictures with their discrepancies.
fn pointset_figures(s: &mut String, root: &Path, p: &Value) {
    figure(
        s,
        root,
        "pointsets/lecture_rng_vs_halton23.png",
        "Default RNG vs Halton(2, 3)",
        &format!(
            "Centered L2 discrepancy (squared): independent {}, Halton(2, 3) {}.",
            e3(num(p, "/result/lecture/rng_vs_halton23/0/cd")),
            e3(num(p, "/result/lecture/rng_vs_halton23/1/cd"))
        ),
    );
    figure(
        s,
        root,
        "pointsets/lecture_halton_29_31.png",
        "Halton(29, 31): plain vs scrambled",
        &format!(
            "Centered L2 discrepancy of the 2D projection: plain {}, permuted {}: the plain pair's correlation artefact is {:.1}x the permuted one.",
            e3(num(p, "/result/lecture/halton_high_pair/0/cd")),
            e3(num(p, "/result/lecture/halton_high_pair/2/cd")),
            num(p, "/result/lecture/artefact_ratio").unwrap_or(f64::NAN)
        ),
    );
}

fn images_of(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().to_string())
                .filter(|n| n.ends_with(".png"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em;max-width:1200px}table{border-collapse:collapse;margin:1em 0}\
     td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%;text-align:left}\
     .pass{color:#070}.fail{color:#b00;font-weight:bold}img{max-width:100%;border:1px solid #eee}\
     figure{margin:1.5em 0}figcaption{max-width:900px}.thumbs img{max-width:380px;margin:4px}";

fn verdict(passed: bool) -> (&'static str, &'static str) {
    if passed {
        ("pass", "PASS")
    } else {
        ("fail", "FAIL")
    }
}

/// The page head, the overall verdict and the table of verdicts. No timings: they differ on every
/// run, so they stay in each experiment's `run.json` and the committed page changes only when a
/// result does.
fn head(scale: &str, rows: &[Row]) -> String {
    let (class, word) = verdict(rows.iter().all(|r| r.passed));
    let mut h = format!(
        "<!doctype html>\n<html lang=en><meta charset=utf-8><title>mcverify report</title>\n<style>{STYLE}</style>\n"
    );
    let _ = writeln!(
        h,
        "<h1>mcverify report</h1>\n<p>Scale <b>{}</b>, mcverify {}. Overall: <span class={class}>{word}</span>. Every number below is read from the linked <code>result.json</code> files (spec, seed and version inside). Timings and host of a run are in the <code>run.json</code> beside each result (written by every run, not kept in version control); the benchmark's timings are in <code>bench/bench.json</code>.</p>",
        html::esc(scale),
        env!("CARGO_PKG_VERSION"),
    );
    h.push_str("<h2 id=summary>Verdicts</h2>\n<table><tr><th>experiment</th><th>kind</th><th>verdict</th><th>summary</th></tr>\n");
    for r in rows {
        let (class, word) = verdict(r.passed);
        let _ = writeln!(
            h,
            "<tr><td><a href=\"#{d}\">{d}</a></td><td>{}</td><td class={class}>{word}</td><td>{}</td></tr>",
            html::esc(&r.kind),
            html::esc(&r.summary),
            d = html::esc(&r.dir),
        );
    }
    h.push_str("</table>\n");
    h
}

/// A render experiment's curves: RMSE at the largest spp and the fitted slope.
fn render_table(result: &Value) -> String {
    let Some(curves) = result.pointer("/result/curves").and_then(Value::as_array) else {
        return String::new();
    };
    let mut h = String::from(
        "<table><tr><th>strategy</th><th>sampler</th><th>RMSE at the largest spp</th><th>fitted slope</th><th>MSE / independent's</th></tr>\n",
    );
    for c in curves {
        let last = c["points"].as_array().and_then(|p| p.last());
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.3} &plusmn; {:.3}</td><td>{}</td></tr>",
            html::esc(c["strategy"].as_str().unwrap_or("")),
            html::esc(c["sampler"].as_str().unwrap_or("")),
            last.map_or("n/a".into(), |p| format!(
                "{:.4e} at {} spp",
                p["rmse"].as_f64().unwrap_or(f64::NAN),
                p["spp"]
            )),
            c["slope"].as_f64().unwrap_or(f64::NAN),
            c["slope_se"].as_f64().unwrap_or(f64::NAN),
            c["mse_ratio"]
                .as_f64()
                .map_or("&mdash;".into(), |q| format!("{q:.3}")),
        );
    }
    h.push_str("</table>\n");
    h
}

/// One experiment's section: its files, its own Markdown summary (with the images it shows), a
/// render's curve table, then thumbnails of the images the summary does not show.
fn section(root: &Path, r: &Row) -> String {
    let dir = root.join(&r.dir);
    let d = html::esc(&r.dir);
    // Benchmarks write bench.json (timings are not reproducible), everything else result.json.
    // Not run.json: it is not kept in version control, so a fresh checkout would lack it.
    let json = ["result.json", "bench.json"]
        .into_iter()
        .filter(|f| dir.join(f).exists())
        .map(|f| format!("<a href=\"{d}/{f}\">{f}</a>"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut h = format!(
        "<h2 id=\"{d}\">{d}</h2>\n<p>Spec <code>{}</code>; {json}.</p>\n<p>{}</p>\n",
        html::esc(&r.spec),
        html::esc(&r.summary)
    );
    if dir.join("index.html").exists() {
        let _ = writeln!(h, "<p><a href=\"{d}/index.html\">Its own page</a>.</p>");
    }
    let md = ["README.md", "summary.md"]
        .iter()
        .find_map(|m| std::fs::read_to_string(dir.join(m)).ok())
        .map(|m| html::markdown_to_html(&m, &r.dir))
        .unwrap_or_default();
    h.push_str(&md.html);
    if r.kind == "render"
        && let Some(v) = read_json(&dir.join("result.json"))
    {
        h.push_str(&render_table(&v));
    }
    let rest: Vec<String> = images_of(&dir)
        .into_iter()
        .filter(|i| !md.images.contains(i))
        .map(|i| format!("{}/{i}", r.dir))
        .collect();
    h.push_str(&html::thumbnails(&rest));
    h
}

/// The BSDF section: each model's verdict, from the `bsdf` experiment's `result.json` (its
/// consistency table, heat maps and furnace plots follow in its own section).
fn bsdf_section(root: &Path, rows: &[Row]) -> String {
    let Some(row) = rows.iter().find(|r| r.kind == "bsdf") else {
        return String::new();
    };
    let Some(v) = read_json(&root.join(&row.dir).join("result.json")) else {
        return String::new();
    };
    let d = html::esc(&row.dir);
    let mut s = format!(
        "<h2 id=bsdfs>BSDFs: sample, eval and pdf checked against each other</h2>\n<p>Every shipped BSDF at its sweep of incident directions and every planted BSDF bug, through the adapter users call (<code>check::bsdf</code>): {} statistical tests at alpha = {} each, family-wise {}. The consistency table (every check per model and direction, the p-values, the furnace albedos), the heat maps per direction and the furnace plots: <a href=\"#{d}\">{d}</a>.</p>\n<table><tr><th>model</th><th>expected check</th><th>rejected by</th><th>verdict</th></tr>\n",
        v.pointer("/result/tests")
            .and_then(Value::as_u64)
            .unwrap_or(0),
        e3(num(&v, "/result/alpha_per_test")),
        num(&v, "/result/family_alpha").unwrap_or(f64::NAN),
    );
    for m in v
        .pointer("/result/models")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        let pass = m["pass"].as_bool().unwrap_or(false);
        let (class, word) = verdict(pass);
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class={class}>{word}</td></tr>",
            html::esc(m["name"].as_str().unwrap_or("")),
            html::esc(m["expected_check"].as_str().unwrap_or("-")),
            html::esc(m["check"].as_str().unwrap_or("(accepted)")),
        );
    }
    s.push_str("</table>\n");
    s
}

/// The directory, under the report root, of the side-by-side table against Mitsuba 3 that
/// `scripts/side_by_side_mitsuba.py` writes and commits (not an experiment: no spec runs it).
pub const MITSUBA_SIDE_BY_SIDE: &str = "mitsuba-side-by-side";

/// A short entry linking the script-produced Mitsuba side-by-side table when its `summary.md`
/// exists under `root`. Kept apart from the verdicts: the report neither runs nor regenerates it,
/// so its date and command are in the linked file, not in this run.
fn side_by_side_entry(root: &Path) -> String {
    let dir = root.join(MITSUBA_SIDE_BY_SIDE);
    if !dir.join("summary.md").is_file() {
        return String::new();
    }
    let d = MITSUBA_SIDE_BY_SIDE;
    let raw = if dir.join("results.json").is_file() {
        format!(", raw runs in <a href=\"{d}/results.json\">results.json</a>")
    } else {
        String::new()
    };
    format!(
        "<h2 id=mitsuba-side-by-side>Side by side with Mitsuba 3 (script-produced)</h2>\n<p>Every planted bug and its correct twin through Mitsuba 3's <code>mitsuba.chi2.ChiSquareTest</code> at its defaults and through <code>mcverify chi2</code>, at several seeds and sample counts: <a href=\"{d}/summary.md\">{d}/summary.md</a>{raw}. A committed table produced by <code>scripts/side_by_side_mitsuba.py</code> (optional tooling, needs Mitsuba 3); this report does not run or regenerate it.</p>\n"
    )
}

/// Write `root/index.html` for the experiments in `rows` (already run into `root/<dir>`).
pub fn write(root: &Path, scale: &str, rows: &[Row]) -> Result<(), OutputError> {
    let mut h = head(scale, rows);
    h.push_str(&side_by_side_entry(root));
    h.push_str(&lecture_section(root));
    h.push_str(&bsdf_section(root, rows));
    for r in rows {
        h.push_str(&section(root, r));
    }
    h.push_str("</html>\n");
    write_text(&root.join("index.html"), &h)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("mcverify-index-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// The entry appears only when the script's summary is there, links it (and the raw runs when
    /// present), and says that the report does not regenerate it.
    #[test]
    fn side_by_side_entry_links_the_committed_table_only_when_present() {
        let root = scratch("side-by-side");
        assert_eq!(side_by_side_entry(&root), "");
        let dir = root.join(MITSUBA_SIDE_BY_SIDE);
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(
            side_by_side_entry(&root),
            "",
            "a directory without summary.md"
        );
        std::fs::write(dir.join("summary.md"), "# t\n").unwrap();
        let e = side_by_side_entry(&root);
        assert!(
            e.contains("href=\"mitsuba-side-by-side/summary.md\""),
            "{e}"
        );
        assert!(!e.contains("results.json"), "{e}");
        assert!(e.contains("does not run or regenerate it"), "{e}");
        std::fs::write(dir.join("results.json"), "{}").unwrap();
        assert!(side_by_side_entry(&root).contains("href=\"mitsuba-side-by-side/results.json\""));
        write(&root, "quick", &[]).unwrap();
        let page = std::fs::read_to_string(root.join("index.html")).unwrap();
        assert!(
            page.contains("id=mitsuba-side-by-side"),
            "the index carries the entry"
        );
        let _ = std::fs::remove_dir_all(&root);
    }
}
