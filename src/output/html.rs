//! HTML pieces for the report pages: escaping, a linked image, a figure with caption, and the
//! conversion of the experiments' own Markdown summaries (pulldown-cmark, CommonMark with tables).

use pulldown_cmark::{CowStr, Event, HeadingLevel, Options, Parser, Tag, TagEnd};
use std::fmt::Write as _;

/// Escape text for HTML (element content and quoted attribute values).
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An image that links to itself (`src` is already a page-relative URL; it is escaped here).
pub fn linked_image(src: &str, alt: &str) -> String {
    format!(
        "<a href=\"{0}\"><img loading=lazy src=\"{0}\" alt=\"{1}\"></a>",
        esc(src),
        esc(alt)
    )
}

/// A figure: the image `src` (linked to itself) with a bold `title` and a caption. `caption` is
/// HTML (it may hold entities such as `&pi;`); the title is escaped here.
pub fn figure(src: &str, title: &str, caption: &str) -> String {
    format!(
        "<figure>{}<figcaption><b>{}</b>. {caption}</figcaption></figure>\n",
        linked_image(src, title),
        esc(title)
    )
}

/// A Markdown summary converted to HTML.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MarkdownHtml {
    /// The HTML fragment.
    pub html: String,
    /// The images it shows, as written in the Markdown (relative to the Markdown file).
    pub images: Vec<String>,
}

/// Whether a link target is relative to the page (not a URL with a scheme, not absolute, not an
/// anchor): those are rebased onto the Markdown file's directory.
fn is_relative(dest: &str) -> bool {
    !(dest.is_empty() || dest.starts_with('#') || dest.starts_with('/') || dest.contains("://"))
}

fn rebase(base: &str, dest: &str) -> String {
    if base.is_empty() || !is_relative(dest) {
        dest.to_string()
    } else {
        format!("{base}/{dest}")
    }
}

/// Convert an experiment's Markdown summary (a `README.md` or `summary.md` in directory `base` of
/// the report root) into an HTML fragment for the index page. Headings move down two levels (they
/// sit under the page's h2 per experiment); relative links and images are rebased onto `base`;
/// images become lazy-loading thumbnails linked to the full image. Raw HTML in the Markdown is
/// shown as text: the summaries are data, not markup.
pub fn markdown_to_html(md: &str, base: &str) -> MarkdownHtml {
    let mut images = Vec::new();
    // Inside an image: its destination and the alt text gathered from the events it holds.
    let mut image: Option<(String, String)> = None;
    let mut events = Vec::new();
    for ev in Parser::new_ext(md, Options::ENABLE_TABLES) {
        if let Some((_, alt)) = image.as_mut() {
            match ev {
                Event::End(TagEnd::Image) => {
                    let (src, alt) = image.take().unwrap_or_default();
                    let html = linked_image(&rebase(base, &src), &alt);
                    events.push(Event::InlineHtml(html.into()));
                    images.push(src);
                }
                Event::Text(t) | Event::Code(t) => alt.push_str(&t),
                _ => {}
            }
            continue;
        }
        events.push(match ev {
            Event::Start(Tag::Image { dest_url, .. }) => {
                image = Some((dest_url.to_string(), String::new()));
                continue;
            }
            Event::Start(Tag::Heading {
                level,
                id,
                classes,
                attrs,
            }) => Event::Start(Tag::Heading {
                level: deeper(level),
                id,
                classes,
                attrs,
            }),
            Event::End(TagEnd::Heading(level)) => Event::End(TagEnd::Heading(deeper(level))),
            Event::Start(Tag::Link {
                link_type,
                dest_url,
                title,
                id,
            }) => Event::Start(Tag::Link {
                link_type,
                dest_url: CowStr::from(rebase(base, &dest_url)),
                title,
                id,
            }),
            Event::Html(t) | Event::InlineHtml(t) => Event::Text(t),
            ev => ev,
        });
    }
    let mut html = String::new();
    pulldown_cmark::html::push_html(&mut html, events.into_iter());
    MarkdownHtml { html, images }
}

/// Two heading levels down, at most h6.
fn deeper(level: HeadingLevel) -> HeadingLevel {
    HeadingLevel::try_from((level as usize + 2).min(6)).unwrap_or(HeadingLevel::H6)
}

/// A `<div class=thumbs>` of linked images (page-relative URLs), or nothing for no images.
pub fn thumbnails(srcs: &[String]) -> String {
    if srcs.is_empty() {
        return String::new();
    }
    let mut s = String::from("<div class=thumbs>\n");
    for src in srcs {
        let name = src.rsplit('/').next().unwrap_or(src);
        let _ = writeln!(
            s,
            "<a href=\"{0}\" title=\"{1}\"><img loading=lazy src=\"{0}\" alt=\"{1}\"></a>",
            esc(src),
            esc(name)
        );
    }
    s.push_str("</div>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_headings_tables_code_and_images() {
        let m = markdown_to_html(
            "# T\n\ntext <b>\nmore `x<1` and **y**\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n![x *y*](p.png)\n\n[json](result.json), [web](https://example.org)\n",
            "d",
        );
        let h = &m.html;
        assert!(h.contains("<h3>T</h3>"), "{h}");
        assert!(h.contains("text &lt;b&gt;"), "{h}");
        assert!(
            h.contains("more <code>x&lt;1</code> and <strong>y</strong>"),
            "{h}"
        );
        assert!(h.contains("<th>a</th>") && h.contains("<td>2</td>"), "{h}");
        assert!(!h.contains("---"), "{h}");
        assert!(
            h.contains("<a href=\"d/p.png\"><img loading=lazy src=\"d/p.png\" alt=\"x y\"></a>"),
            "{h}"
        );
        assert!(h.contains("href=\"d/result.json\""), "{h}");
        assert!(h.contains("href=\"https://example.org\""), "{h}");
        assert_eq!(m.images, ["p.png"]);
    }

    #[test]
    fn deep_headings_stop_at_h6() {
        let h = markdown_to_html("#### four\n\n###### six\n", "").html;
        assert!(
            h.contains("<h6>four</h6>") && h.contains("<h6>six</h6>"),
            "{h}"
        );
    }
}
