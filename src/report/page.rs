//! A report page: sections of text, tables and figures, written as one self-contained HTML
//! file (figures inlined as SVG, no network) and as Markdown (figures as files beside it).

use std::fmt::Write as _;

/// How a computed value compares with the paper's claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Within the stated tolerance.
    Agrees,
    /// Outside it.
    Differs,
    /// The paper's statement is qualitative or not comparable as a number.
    Qualitative,
}

impl Verdict {
    /// Compares `ours` with `paper` within a relative tolerance.
    pub fn judge(paper: f64, ours: f64, rel_tol: f64) -> Verdict {
        if ours.is_finite() && (ours - paper).abs() <= rel_tol * paper.abs() {
            Verdict::Agrees
        } else {
            Verdict::Differs
        }
    }

    /// Short label for tables.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Differs => "differs",
            Verdict::Qualitative => "see note",
        }
    }
}

/// One row of the claims table: what the paper says, what we computed, and how they compare.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Claim {
    /// The quantity, in words.
    pub quantity: String,
    /// The paper's statement.
    pub paper: String,
    /// Our computed value, formatted.
    pub ours: String,
    /// The comparison.
    pub verdict: Verdict,
    /// A short plain explanation where we differ, or how it was computed.
    pub note: String,
}

/// A figure: a stem for its files and its SVG text.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem (`bode` for `bode.svg`/`bode.png`).
    pub stem: String,
    /// Caption under the figure.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
    /// The same figure as PNG (empty if not rendered).
    pub png: Vec<u8>,
    /// What [`crate::plot::Figure::check`] found (a legend over data, an axis with fewer
    /// than three labelled ticks); empty for a good figure.
    pub problems: Vec<String>,
}

/// A table with a header row.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column headings.
    pub header: Vec<String>,
    /// Rows of cells (plain text).
    pub rows: Vec<Vec<String>>,
}

/// A block of a section, in order.
#[derive(Debug, Clone)]
pub enum Block {
    /// A paragraph of plain text.
    Text(String),
    /// A table.
    Table(Table),
    /// A figure.
    Figure(Figure),
}

/// A section with a heading.
#[derive(Debug, Clone)]
pub struct Section {
    /// Heading.
    pub heading: String,
    /// Content in order.
    pub blocks: Vec<Block>,
}

impl Section {
    /// An empty section.
    pub fn new(heading: impl Into<String>) -> Self {
        Section {
            heading: heading.into(),
            blocks: Vec::new(),
        }
    }

    /// Adds a paragraph.
    pub fn text(&mut self, t: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Text(t.into()));
        self
    }

    /// Adds a table.
    pub fn table(&mut self, t: Table) -> &mut Self {
        self.blocks.push(Block::Table(t));
        self
    }

    /// Adds a figure.
    pub fn figure(&mut self, f: Figure) -> &mut Self {
        self.blocks.push(Block::Figure(f));
        self
    }
}

/// The whole page.
#[derive(Debug, Clone, Default)]
pub struct Page {
    /// Title.
    pub title: String,
    /// A line under the title (e.g. "quick run: shortened simulations").
    pub subtitle: String,
    /// Sections in order.
    pub sections: Vec<Section>,
}

/// Escapes text for HTML (the crate's one helper, [`crate::io::escape_html`]).
pub fn html_escape(s: &str) -> String {
    crate::io::escape_html(s)
}

/// An SVG document without its XML prolog, ready to inline in HTML.
/// The `width` attribute of the `<svg>` element (px).
fn svg_width(svg: &str) -> Option<u32> {
    let tag = &svg[svg.find("<svg")?..];
    let tag = &tag[..tag.find('>')?];
    let w = &tag[tag.find(" width=\"")? + 8..];
    w[..w.find('"')?].parse().ok()
}

fn inline_svg(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

impl Page {
    /// All figures of the page, in order.
    pub fn figures(&self) -> impl Iterator<Item = &Figure> {
        self.sections.iter().flat_map(|s| {
            s.blocks.iter().filter_map(|b| match b {
                Block::Figure(f) => Some(f),
                _ => None,
            })
        })
    }

    /// One self-contained HTML document.
    pub fn to_html(&self) -> String {
        let mut h = String::new();
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{}</title>\n<style>\n{}\n</style>\n</head>\n<body>\n<main>\n<h1>{}</h1>\n",
            html_escape(&self.title),
            CSS,
            html_escape(&self.title)
        );
        if !self.subtitle.is_empty() {
            let _ = writeln!(
                h,
                "<p class=\"subtitle\">{}</p>",
                html_escape(&self.subtitle)
            );
        }
        h.push_str("<nav><ol>\n");
        for (i, s) in self.sections.iter().enumerate() {
            let _ = writeln!(
                h,
                "<li><a href=\"#s{}\">{}</a></li>",
                i + 1,
                html_escape(&s.heading)
            );
        }
        h.push_str("</ol></nav>\n");
        for (i, s) in self.sections.iter().enumerate() {
            let _ = writeln!(
                h,
                "<section id=\"s{}\">\n<h2>{}</h2>",
                i + 1,
                html_escape(&s.heading)
            );
            for b in &s.blocks {
                match b {
                    Block::Text(t) => {
                        let _ = writeln!(h, "<p>{}</p>", html_escape(t));
                    }
                    Block::Table(t) => {
                        h.push_str("<div class=\"table\"><table>\n<thead><tr>");
                        for c in &t.header {
                            let _ = write!(h, "<th>{}</th>", html_escape(c));
                        }
                        h.push_str("</tr></thead>\n<tbody>\n");
                        for r in &t.rows {
                            h.push_str("<tr>");
                            for c in r {
                                let class = match c.as_str() {
                                    "agrees" => " class=\"agrees\"",
                                    "differs" => " class=\"differs\"",
                                    _ => "",
                                };
                                let _ = write!(h, "<td{}>{}</td>", class, html_escape(c));
                            }
                            h.push_str("</tr>\n");
                        }
                        h.push_str("</tbody></table></div>\n");
                    }
                    Block::Figure(f) => {
                        // On a narrow screen a figure keeps 85 % of its size (tick labels
                        // of 14 px or more) and scrolls sideways, like a wide table, rather
                        // than shrinking its text below legibility.
                        let min = svg_width(&f.svg).map_or(0, |w| w * 85 / 100);
                        let _ = writeln!(
                            h,
                            "<figure id=\"fig-{}\">\n<div class=\"scroll\"><div style=\"min-width:{min}px\">{}</div></div>\n<figcaption>{}</figcaption>\n</figure>",
                            html_escape(&f.stem),
                            inline_svg(&f.svg),
                            html_escape(&f.caption)
                        );
                    }
                }
            }
            h.push_str("</section>\n");
        }
        h.push_str("</main>\n</body>\n</html>\n");
        h
    }

    /// Markdown, with figures referenced as `stem.svg` files beside it.
    pub fn to_markdown(&self) -> String {
        // Every text goes through the Markdown escape: a design name is never raw HTML.
        use crate::io::escape_markdown as md;
        let mut m = format!("# {}\n\n", md(&self.title));
        if !self.subtitle.is_empty() {
            let _ = writeln!(m, "_{}_\n", md(&self.subtitle));
        }
        for s in &self.sections {
            let _ = writeln!(m, "## {}\n", md(&s.heading));
            for b in &s.blocks {
                match b {
                    Block::Text(t) => {
                        let _ = writeln!(m, "{}\n", md(t));
                    }
                    Block::Table(t) => {
                        let cell = |c: &str| md(c).replace('|', "\\|").replace('\n', " ");
                        let _ = writeln!(
                            m,
                            "| {} |",
                            t.header
                                .iter()
                                .map(|c| cell(c))
                                .collect::<Vec<_>>()
                                .join(" | ")
                        );
                        let _ = writeln!(m, "|{}", "---|".repeat(t.header.len()));
                        for r in &t.rows {
                            let _ = writeln!(
                                m,
                                "| {} |",
                                r.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")
                            );
                        }
                        m.push('\n');
                    }
                    Block::Figure(f) => {
                        let _ = writeln!(
                            m,
                            "![{}]({}.svg)\n\n_{}_\n",
                            md(&f.stem),
                            f.stem,
                            md(&f.caption)
                        );
                    }
                }
            }
        }
        m
    }
}

const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:0;background:#fafafa;color:#222}\
main{max-width:1000px;margin:0 auto;padding:1.5em;background:#fff}\
h1{margin-bottom:0.2em}.subtitle{color:#a33;font-weight:600}\
h2{border-bottom:1px solid #ddd;padding-bottom:0.2em;margin-top:2em}\
figure{margin:1.5em 0}figure svg{width:100%;height:auto;border:1px solid #eee;box-sizing:border-box;display:block}\
.scroll{overflow-x:auto}@media (max-width:900px){main{padding:0.8em}}\
figcaption{font-size:0.9em;color:#444;margin-top:0.4em}\
.table{overflow-x:auto}table{border-collapse:collapse;font-size:0.9em;width:100%}\
th,td{border:1px solid #ddd;padding:0.35em 0.5em;text-align:left;vertical-align:top}\
th{background:#f0f0f0}td.agrees{background:#e6f4e6}td.differs{background:#fbe9e7}\
nav ol{columns:2;font-size:0.95em}";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn html_is_self_contained_and_escaped() {
        let mut s = Section::new("A < B");
        s.text("x & y").table(Table {
            header: vec!["q".into(), "v".into()],
            rows: vec![vec!["a|b".into(), "agrees".into()]],
        });
        s.figure(Figure {
            stem: "f".into(),
            caption: "cap".into(),
            svg: "<?xml version=\"1.0\"?>\n<svg width=\"1\"></svg>".into(),
            png: Vec::new(),
            problems: Vec::new(),
        });
        let p = Page {
            title: "T".into(),
            subtitle: String::new(),
            sections: vec![s],
        };
        let h = p.to_html();
        assert!(h.contains("A &lt; B") && h.contains("x &amp; y"));
        assert!(h.contains("<svg width=\"1\"></svg>") && !h.contains("<?xml"));
        assert!(!h.contains("http://") && !h.contains("https://"));
        let m = p.to_markdown();
        assert!(m.contains("a\\|b") && m.contains("![f](f.svg)"));
        assert_eq!(
            svg_width("<?xml?><svg width=\"1100\" height=\"5\">"),
            Some(1100)
        );
        assert_eq!(svg_width("<svg height=\"5\">"), None);
    }

    #[test]
    fn verdicts() {
        assert_eq!(Verdict::judge(35.0, 30.0, 0.2), Verdict::Agrees);
        assert_eq!(Verdict::judge(50.0, 59.0, 0.1), Verdict::Differs);
        assert_eq!(Verdict::judge(1.0, f64::NAN, 0.1), Verdict::Differs);
    }
}
