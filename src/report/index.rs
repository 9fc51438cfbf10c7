//! `reports/index.html`: the page a newcomer opens. A static file (no scripts, no network) with
//! the summary table of every verdict, the lecture's figures from the live runs beside the numbers
//! that explain them, then every experiment's plots and tables, each linked to its JSON.
//!
//! The page is built from the files the experiments wrote (their `result.json` and images), so it
//! never recomputes or restates a number differently from the JSON.

use super::{ReportError, write_text};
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
    /// Wall time in seconds.
    pub seconds: f64,
}

/// Escape text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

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

/// Escape a line of Markdown text and turn its `code` spans and **bold** runs into HTML.
fn inline(s: &str) -> String {
    let mut out = String::new();
    for (i, part) in esc(s).split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{part}</code>");
        } else {
            for (j, p) in part.split("**").enumerate() {
                if j % 2 == 1 {
                    let _ = write!(out, "<b>{p}</b>");
                } else {
                    out.push_str(p);
                }
            }
        }
    }
    out
}

/// A minimal Markdown-to-HTML conversion for the reports' own summaries: headings, pipe tables,
/// images on their own line, paragraphs, `code` and **bold**.
pub fn markdown_to_html(md: &str, base: &str) -> String {
    let mut out = String::new();
    let mut lines = md.lines().peekable();
    while let Some(line) = lines.next() {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(h) = t.strip_prefix('#') {
            let level = 1 + h.chars().take_while(|&c| c == '#').count();
            let text = h.trim_start_matches('#').trim();
            // Nested under the page's own h2 per experiment.
            let l = (level + 2).min(6);
            let _ = writeln!(out, "<h{l}>{}</h{l}>", inline(text));
        } else if t.starts_with('|') {
            out.push_str("<table>\n");
            let mut rows = vec![t.to_string()];
            while let Some(n) = lines.peek() {
                if n.trim().starts_with('|') {
                    rows.push(n.trim().to_string());
                    lines.next();
                } else {
                    break;
                }
            }
            for (i, r) in rows.iter().enumerate() {
                let cells: Vec<&str> = r.trim_matches('|').split('|').map(str::trim).collect();
                if cells
                    .iter()
                    .all(|c| !c.is_empty() && c.chars().all(|ch| "-: ".contains(ch)))
                {
                    continue; // the header separator
                }
                let tag = if i == 0 { "th" } else { "td" };
                out.push_str("<tr>");
                for c in cells {
                    let _ = write!(out, "<{tag}>{}</{tag}>", inline(c));
                }
                out.push_str("</tr>\n");
            }
            out.push_str("</table>\n");
        } else if let Some(rest) = t.strip_prefix("![")
            && let Some((alt, src)) = rest.split_once("](")
            && let Some(src) = src.strip_suffix(')')
        {
            let _ = writeln!(
                out,
                "<p><a href=\"{base}/{0}\"><img loading=lazy src=\"{base}/{0}\" alt=\"{1}\"></a></p>",
                esc(src),
                esc(alt)
            );
        } else {
            let mut para = t.to_string();
            while let Some(n) = lines.peek() {
                let n = n.trim();
                if n.is_empty() || n.starts_with('|') || n.starts_with('#') || n.starts_with("![") {
                    break;
                }
                para.push(' ');
                para.push_str(n);
                lines.next();
            }
            let _ = writeln!(out, "<p>{}</p>", inline(&para));
        }
    }
    out
}

fn figure(out: &mut String, root: &Path, img: &str, title: &str, text: &str) {
    if !root.join(img).exists() {
        return;
    }
    let _ = writeln!(
        out,
        "<figure><a href=\"{img}\"><img loading=lazy src=\"{img}\" alt=\"{t}\"></a><figcaption><b>{t}</b>. {text}</figcaption></figure>",
        t = esc(title),
    );
}

/// The lecture's figures, each beside its number, from whichever reports exist.
fn lecture_section(root: &Path) -> String {
    let mut s = String::from(
        "<h2 id=lecture-figures>The lecture's figures, from live runs</h2>\n<p>Each picture of <i>Monte Carlo Integration II</i>, made by this code, with the number that explains it.</p>\n",
    );
    if let Some(l) = read_json(&root.join("lecture/result.json")) {
        let inner = |i: usize| num(&l, &format!("/result/disks/{i}/inner_fraction/measured"));
        figure(
            &mut s,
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
            &mut s,
            root,
            "lecture/polar_histogram.png",
            "Histogram of polar-transformed samples against the PDF through the Jacobian (log colour)",
            &format!(
                "{} naive polar samples (left) against 1/(2&pi;r) from |J| = 2&pi;r (right). Chi-square p-value against the Jacobian density {}; against the uniform claim 1/&pi; {}.",
                num(&l, "/result/polar_histogram/samples").unwrap_or(0.0),
                e3(num(&l, "/result/polar_histogram/p_value_jacobian")),
                e3(num(&l, "/result/polar_histogram/p_value_uniform_claim"))
            ),
        );
        let _ = writeln!(
            s,
            "<p><b>Rejection sampling from the square.</b> Acceptance rate {} (99 % interval [{}, {}]) against &pi;/4 = 0.7854; {} uniforms per sample against 8/&pi; = 2.5465.</p>",
            f4(num(&l, "/result/rejection/acceptance/measured")),
            f4(num(&l, "/result/rejection/acceptance/interval_99/0")),
            f4(num(&l, "/result/rejection/acceptance/interval_99/1")),
            f4(num(&l, "/result/rejection/uniforms_per_sample")),
        );
        figure(
            &mut s,
            root,
            "lecture/hemisphere_warps.png",
            "Uniform vs cosine-weighted hemisphere samples (seen from above)",
            &format!(
                "Mean cos &theta;: uniform {} (theory 1/2), cosine-weighted {} (theory 2/3).",
                f4(num(&l, "/result/hemispheres/0/mean_cos/0")),
                f4(num(&l, "/result/hemispheres/1/mean_cos/0"))
            ),
        );
    }
    if let Some(r) = read_json(&root.join("render-ao-detail/result.json")) {
        let (c, u) = (
            rmse_at(&r, "ao-cosine", 128),
            rmse_at(&r, "ao-uniform", 128),
        );
        let text = match (c, u) {
            (Some((spp, c)), Some((_, u))) => format!(
                "RMSE at {spp} spp: cosine-weighted {c:.4}, uniform {u:.4}: importance sampling the cosine cuts the variance {:.2}x.",
                (u / c).powi(2)
            ),
            _ => String::new(),
        };
        figure(
            &mut s,
            root,
            "render-ao-detail/grid.png",
            "Ambient occlusion, cosine-weighted vs uniform directions (100 spp)",
            &text,
        );
    }
    if let Some(r) = read_json(&root.join("render-small-light/result.json")) {
        let (l, u) = (
            rmse_at(&r, "direct-light", 128),
            rmse_at(&r, "direct-uniform", 128),
        );
        let text = match (l, u) {
            (Some((spp, l)), Some((_, u))) => format!(
                "RMSE at {spp} spp: light-source sampling {l:.4}, uniform hemisphere {u:.4} ({:.0}x the variance).",
                (u / l).powi(2)
            ),
            _ => String::new(),
        };
        figure(
            &mut s,
            root,
            "render-small-light/grid.png",
            "100 samples per pixel: hemisphere vs light-source sampling",
            &text,
        );
    }
    if let Some(p) = read_json(&root.join("pointsets/result.json")) {
        figure(
            &mut s,
            root,
            "pointsets/lecture_rng_vs_halton23.png",
            "Default RNG vs Halton(2, 3)",
            &format!(
                "Centered L2 discrepancy (squared): independent {}, Halton(2, 3) {}.",
                e3(num(&p, "/result/lecture/rng_vs_halton23/0/cd")),
                e3(num(&p, "/result/lecture/rng_vs_halton23/1/cd"))
            ),
        );
        figure(
            &mut s,
            root,
            "pointsets/lecture_halton_29_31.png",
            "Halton(29, 31): plain vs scrambled",
            &format!(
                "Centered L2 discrepancy of the 2D projection: plain {}, permuted {}: the plain pair's correlation artefact is {:.1}x the permuted one.",
                e3(num(&p, "/result/lecture/halton_high_pair/0/cd")),
                e3(num(&p, "/result/lecture/halton_high_pair/2/cd")),
                num(&p, "/result/lecture/artefact_ratio").unwrap_or(f64::NAN)
            ),
        );
    }
    s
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

/// Write `root/index.html` for the experiments in `rows` (already run into `root/<dir>`).
pub fn write(root: &Path, scale: &str, rows: &[Row]) -> Result<(), ReportError> {
    let all_pass = rows.iter().all(|r| r.passed);
    let mut h = String::from(
        "<!doctype html>\n<html lang=en><meta charset=utf-8><title>mcverify report</title>\n<style>\
         body{font-family:sans-serif;margin:2em;max-width:1200px}table{border-collapse:collapse;margin:1em 0}\
         td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%;text-align:left}\
         .pass{color:#070}.fail{color:#b00;font-weight:bold}img{max-width:100%;border:1px solid #eee}\
         figure{margin:1.5em 0}figcaption{max-width:900px}.thumbs img{max-width:380px;margin:4px}</style>\n",
    );
    let _ = writeln!(
        h,
        "<h1>mcverify report</h1>\n<p>Scale <b>{}</b>, mcverify {}. Overall: <span class={}>{}</span>. Every number below is read from the linked <code>result.json</code> files (spec, seed and version inside; timings and host in each <code>run.json</code>; the benchmark's timings in <code>bench/bench.json</code>).</p>",
        esc(scale),
        env!("CARGO_PKG_VERSION"),
        if all_pass { "pass" } else { "fail" },
        if all_pass { "PASS" } else { "FAIL" }
    );
    h.push_str("<h2 id=summary>Verdicts</h2>\n<table><tr><th>experiment</th><th>kind</th><th>verdict</th><th>summary</th><th>time</th></tr>\n");
    for r in rows {
        let _ = writeln!(
            h,
            "<tr><td><a href=\"#{d}\">{d}</a></td><td>{}</td><td class={}>{}</td><td>{}</td><td>{:.1} s</td></tr>",
            esc(&r.kind),
            if r.passed { "pass" } else { "fail" },
            if r.passed { "PASS" } else { "FAIL" },
            esc(&r.summary),
            r.seconds,
            d = esc(&r.dir),
        );
    }
    h.push_str("</table>\n");
    h.push_str(&lecture_section(root));
    for r in rows {
        let dir = root.join(&r.dir);
        let d = esc(&r.dir);
        // Benchmarks write bench.json (timings are not reproducible), everything else result.json.
        let json = ["result.json", "bench.json", "run.json"]
            .into_iter()
            .filter(|f| dir.join(f).exists())
            .map(|f| format!("<a href=\"{d}/{f}\">{f}</a>"))
            .collect::<Vec<_>>()
            .join(", ");
        let _ = writeln!(
            h,
            "<h2 id=\"{d}\">{d}</h2>\n<p>Spec <code>{}</code>; {json}.</p>\n<p>{}</p>",
            esc(&r.spec),
            esc(&r.summary)
        );
        if dir.join("index.html").exists() {
            let _ = writeln!(h, "<p><a href=\"{d}/index.html\">Its own page</a>.</p>");
        }
        let md = ["README.md", "summary.md"]
            .iter()
            .find_map(|m| std::fs::read_to_string(dir.join(m)).ok());
        let shown: Vec<String> = md
            .as_deref()
            .map(|m| {
                h.push_str(&markdown_to_html(m, &r.dir));
                m.lines()
                    .filter_map(|l| l.trim().strip_prefix("!["))
                    .filter_map(|l| {
                        l.split_once("](")
                            .map(|(_, s)| s.trim_end_matches(')').to_string())
                    })
                    .collect()
            })
            .unwrap_or_default();
        if r.kind == "render"
            && let Some(v) = read_json(&dir.join("result.json"))
            && let Some(curves) = v.pointer("/result/curves").and_then(Value::as_array)
        {
            h.push_str("<table><tr><th>strategy</th><th>sampler</th><th>RMSE at the largest spp</th><th>fitted slope</th></tr>\n");
            for c in curves {
                let last = c["points"].as_array().and_then(|p| p.last());
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.3} &plusmn; {:.3}</td></tr>",
                    esc(c["strategy"].as_str().unwrap_or("")),
                    esc(c["sampler"].as_str().unwrap_or("")),
                    last.map_or("n/a".into(), |p| format!(
                        "{:.4e} at {} spp",
                        p["rmse"].as_f64().unwrap_or(f64::NAN),
                        p["spp"]
                    )),
                    c["slope"].as_f64().unwrap_or(f64::NAN),
                    c["slope_se"].as_f64().unwrap_or(f64::NAN),
                );
            }
            h.push_str("</table>\n");
        }
        let rest: Vec<String> = images_of(&dir)
            .into_iter()
            .filter(|i| !shown.contains(i))
            .collect();
        if !rest.is_empty() {
            h.push_str("<div class=thumbs>\n");
            for i in rest {
                let _ = writeln!(
                    h,
                    "<a href=\"{d}/{0}\" title=\"{0}\"><img loading=lazy src=\"{d}/{0}\" alt=\"{0}\"></a>",
                    esc(&i)
                );
            }
            h.push_str("</div>\n");
        }
    }
    h.push_str("</html>\n");
    write_text(&root.join("index.html"), &h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_tables_headings_and_images() {
        let h = markdown_to_html(
            "# T\n\ntext <b>\nmore `x<1` and **y**\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n![x](p.png)\n",
            "d",
        );
        assert!(h.contains("<h3>T</h3>"), "{h}");
        assert!(
            h.contains("<p>text &lt;b&gt; more <code>x&lt;1</code> and <b>y</b></p>"),
            "{h}"
        );
        assert!(h.contains("<tr><th>a</th><th>b</th></tr>"), "{h}");
        assert!(h.contains("<tr><td>1</td><td>2</td></tr>"), "{h}");
        assert!(!h.contains("---"), "{h}");
        assert!(h.contains("src=\"d/p.png\""), "{h}");
    }
}
