//! Every `src` and `href` of the report's HTML points to a file that exists (relative to the
//! page): the committed `reports/` pages, and an index generated from a small fake report.
//! External `http(s)` links and `#anchors` are not checked.

use mcverify::report::index::{self, Row};
use std::path::{Path, PathBuf};

/// The values of every `src=` and `href=` attribute in `html`, quoted or not (the pages write
/// `class=pass` unquoted, so unquoted values must be read too).
fn links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    let bytes = html.as_bytes();
    for name in ["src=", "href="] {
        let mut from = 0;
        while let Some(i) = html[from..].find(name) {
            let at = from + i;
            from = at + name.len();
            // Only a whole attribute name: preceded by whitespace (not `data-src=`).
            if at == 0 || !bytes[at - 1].is_ascii_whitespace() {
                continue;
            }
            let rest = &html[from..];
            let value = match rest.chars().next() {
                Some(q @ ('"' | '\'')) => rest[1..].split(q).next().unwrap_or(""),
                _ => rest
                    .split(|c: char| c.is_ascii_whitespace() || c == '>')
                    .next()
                    .unwrap_or(""),
            };
            out.push(value.replace("&amp;", "&").replace("&quot;", "\""));
        }
    }
    out
}

/// The links of the page at `page` whose target file is missing.
fn broken(page: &Path) -> Vec<String> {
    let html = std::fs::read_to_string(page).unwrap_or_else(|e| panic!("{}: {e}", page.display()));
    let dir = page.parent().unwrap();
    links(&html)
        .into_iter()
        .filter(|l| !(l.starts_with("http://") || l.starts_with("https://") || l.starts_with('#')))
        .filter(|l| {
            let file = l.split(['#', '?']).next().unwrap_or("");
            file.is_empty() || !dir.join(file).is_file()
        })
        .collect()
}

/// Every `.html` file under `root`.
fn pages(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![root.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else if p.extension().is_some_and(|x| x == "html") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_scanner_reads_quoted_and_unquoted_attributes() {
    let l = links(
        "<a href=\"a.json\"><img loading=lazy src='b.png' data-src=no.png></a><a href=c.html>c</a>",
    );
    assert_eq!(l, ["b.png", "a.json", "c.html"]);
}

#[test]
fn committed_report_pages_have_no_broken_links() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports");
    let pages = pages(&root);
    assert!(
        pages.contains(&root.join("index.html")),
        "no reports/index.html"
    );
    for page in pages {
        let bad = broken(&page);
        assert!(bad.is_empty(), "{}: broken links {bad:?}", page.display());
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-links-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_generated_index_links_only_files_that_exist() {
    let root = scratch("index");
    let exp = root.join("fake");
    std::fs::create_dir_all(&exp).unwrap();
    std::fs::write(exp.join("result.json"), "{\"result\": {}}\n").unwrap();
    // run.json is volatile (not committed), so the page must not link it.
    std::fs::write(exp.join("run.json"), "{}\n").unwrap();
    std::fs::write(exp.join("shown.png"), b"not really a PNG").unwrap();
    std::fs::write(exp.join("extra.png"), b"not really a PNG").unwrap();
    std::fs::write(
        exp.join("README.md"),
        "# Fake\n\nSee [the result](result.json) and [the web](https://example.org).\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n![shown](shown.png)\n",
    )
    .unwrap();
    let rows = [Row {
        dir: "fake".into(),
        spec: "experiments/fake.toml".into(),
        kind: "fake".into(),
        passed: true,
        summary: "a fake experiment: <PASS>".into(),
    }];
    index::write(&root, "quick", &rows).unwrap();
    let page = root.join("index.html");
    let html = std::fs::read_to_string(&page).unwrap();
    let l = links(&html);
    for want in [
        "fake/result.json",
        "fake/shown.png",
        "fake/extra.png",
        "#fake",
    ] {
        assert!(l.iter().any(|x| x == want), "no link to {want} in {l:?}");
    }
    assert!(!html.contains("run.json\""), "links run.json: {html}");
    assert!(html.contains("&lt;PASS&gt;"), "summary not escaped: {html}");
    assert_eq!(broken(&page), Vec::<String>::new());
    // A link to a file that is gone is caught (the thumbnail's src and its href).
    std::fs::remove_file(exp.join("extra.png")).unwrap();
    assert_eq!(broken(&page), ["fake/extra.png", "fake/extra.png"]);
}
