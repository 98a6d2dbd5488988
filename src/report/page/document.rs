//! One document model of the index page, written out twice: as HTML ([`Document::html`],
//! self-contained apart from the SVG files it shows) and as Markdown
//! ([`Document::markdown`]). What the page says is decided once, when the [`Document`] is
//! built; the writers only format it.

/// How the columns of a table are aligned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Align {
    /// The first column left, the others right (numbers).
    Numbers,
    /// Every column left (text).
    Text,
}

/// One table cell: its text and, for a solver's name, the colour swatch of the plots.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cell {
    pub text: String,
    /// `#rrggbb`, drawn before the text in HTML.
    pub swatch: Option<String>,
}

impl From<String> for Cell {
    fn from(text: String) -> Self {
        Self { text, swatch: None }
    }
}

impl From<&str> for Cell {
    fn from(text: &str) -> Self {
        Self { text: text.to_string(), swatch: None }
    }
}

/// A block of the page, in reading order.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Block {
    /// A heading: level 2 (sections) or 3 (sub-sections).
    Heading(u8, String),
    /// A paragraph of plain text.
    Paragraph(String),
    /// A table with a header row.
    Table { head: Vec<String>, rows: Vec<Vec<Cell>>, align: Align },
    /// A figure: the SVG file, its number, title and caption.
    Figure { file: String, number: usize, title: String, caption: String },
    /// A short introduction and a bulleted list.
    List { intro: String, items: Vec<String> },
}

impl Block {
    /// A table under the header `head`.
    pub(crate) fn table(head: &[&str], rows: Vec<Vec<Cell>>, align: Align) -> Self {
        Block::Table { head: head.iter().map(|s| s.to_string()).collect(), rows, align }
    }
}

/// The index page: a title and blocks.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Document {
    pub title: String,
    pub blocks: Vec<Block>,
}

/// HTML-escape text.
pub fn escape_html(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// Make text safe inside a Markdown table cell or line (no pipes, no HTML tags, one line).
pub fn escape_md(s: &str) -> String {
    s.replace('\\', "\\\\").replace('|', "\\|").replace('<', "&lt;").replace('>', "&gt;").replace(['\n', '\r'], " ")
}

const STYLE: &str = "<style>\nbody{font-family:sans-serif;max-width:960px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}\n\
     table{border-collapse:collapse;margin:0.5em 0 1.5em 0;font-size:0.9em}\n\
     th,td{border:1px solid #ccc;padding:0.25em 0.6em;text-align:right}\n\
     th{background:#f2f2f2}td:first-child,th:first-child{text-align:left}\n\
     table.text td,table.text th{text-align:left}\n\
     figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}\n\
     figcaption{font-size:0.9em;color:#444}.swatch{display:inline-block;width:0.8em;height:0.8em;margin-right:0.4em;border-radius:2px}\n\
     </style>\n";

impl Document {
    /// index.html.
    pub fn html(&self) -> String {
        let e = escape_html;
        let mut h = String::new();
        h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        h.push_str(&format!("<title>{}</title>\n", e(&self.title)));
        h.push_str(STYLE);
        h.push_str("</head>\n<body>\n");
        h.push_str(&format!("<h1>{}</h1>\n", e(&self.title)));
        for b in &self.blocks {
            match b {
                Block::Heading(level, text) => h.push_str(&format!("<h{level}>{}</h{level}>\n", e(text))),
                Block::Paragraph(text) => h.push_str(&format!("<p>{}</p>\n", e(text))),
                Block::Table { head, rows, align } => {
                    let class = if *align == Align::Text { " class=\"text\"" } else { "" };
                    h.push_str(&format!("<table{class}>\n<tr>"));
                    for c in head {
                        h.push_str(&format!("<th>{}</th>", e(c)));
                    }
                    h.push_str("</tr>\n");
                    for row in rows {
                        h.push_str("<tr>");
                        for c in row {
                            match &c.swatch {
                                Some(hex) => h.push_str(&format!(
                                    "<td><span class=\"swatch\" style=\"background:{hex}\"></span>{}</td>",
                                    e(&c.text)
                                )),
                                None => h.push_str(&format!("<td>{}</td>", e(&c.text))),
                            }
                        }
                        h.push_str("</tr>\n");
                    }
                    h.push_str("</table>\n");
                }
                Block::Figure { file, number, title, caption } => h.push_str(&format!(
                    "<figure id=\"{}\">\n<img src=\"{}\" alt=\"{}\" width=\"800\">\n<figcaption><b>Figure {number}. {}.</b> {}</figcaption>\n</figure>\n",
                    e(file.trim_end_matches(".svg")),
                    e(file),
                    e(title),
                    e(title),
                    e(caption)
                )),
                Block::List { intro, items } => {
                    h.push_str(&format!("<p>{}</p>\n<ul>\n", e(intro)));
                    for i in items {
                        h.push_str(&format!("<li>{}</li>\n", e(i)));
                    }
                    h.push_str("</ul>\n");
                }
            }
        }
        h.push_str("</body>\n</html>\n");
        h
    }

    /// index.md, the same content as [`Document::html`].
    pub fn markdown(&self) -> String {
        let m = escape_md;
        let mut s = format!("# {}\n\n", m(&self.title));
        for b in &self.blocks {
            match b {
                Block::Heading(level, text) => {
                    s.push_str(&format!("{} {}\n\n", "#".repeat(*level as usize), m(text)));
                }
                Block::Paragraph(text) => s.push_str(&format!("{}\n\n", m(text))),
                Block::Table { head, rows, align } => {
                    s.push_str(&format!("| {} |\n|", head.iter().map(|c| m(c)).collect::<Vec<_>>().join(" | ")));
                    for k in 0..head.len() {
                        s.push_str(if k == 0 || *align == Align::Text { "---|" } else { "---:|" });
                    }
                    s.push('\n');
                    for row in rows {
                        s.push_str(&format!(
                            "| {} |\n",
                            row.iter().map(|c| m(&c.text)).collect::<Vec<_>>().join(" | ")
                        ));
                    }
                    s.push('\n');
                }
                Block::Figure { file, number, title, caption } => s.push_str(&format!(
                    "![{}]({file})\n\n**Figure {number}. {}.** {}\n\n",
                    m(title),
                    m(title),
                    m(caption)
                )),
                Block::List { intro, items } => {
                    s.push_str(&format!("{}\n\n", m(intro)));
                    for i in items {
                        s.push_str(&format!("- {}\n", m(i)));
                    }
                    s.push('\n');
                }
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping() {
        assert_eq!(escape_html("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
        assert_eq!(escape_md("a|b\nc <x>"), "a\\|b c &lt;x&gt;");
    }

    #[test]
    fn both_writers_show_every_block() {
        let doc = Document {
            title: "T <1>".into(),
            blocks: vec![
                Block::Heading(2, "Section".into()),
                Block::Paragraph("a | b".into()),
                Block::Table {
                    head: vec!["solver".into(), "time".into()],
                    rows: vec![vec![Cell { text: "newton-ls".into(), swatch: Some("#0072b2".into()) }, "3".into()]],
                    align: Align::Numbers,
                },
                Block::Figure { file: "fig_a.svg".into(), number: 1, title: "A".into(), caption: "cap".into() },
                Block::List { intro: "Not drawn:".into(), items: vec!["B: no data.".into()] },
            ],
        };
        let h = doc.html();
        for want in [
            "<h1>T &lt;1&gt;</h1>",
            "<h2>Section</h2>",
            "background:#0072b2",
            "src=\"fig_a.svg\"",
            "<li>B: no data.</li>",
        ] {
            assert!(h.contains(want), "html lacks {want}");
        }
        let md = doc.markdown();
        for want in [
            "# T &lt;1&gt;",
            "## Section",
            "a \\| b",
            "|---|---:|",
            "| newton-ls | 3 |",
            "![A](fig_a.svg)",
            "- B: no data.",
        ] {
            assert!(md.contains(want), "markdown lacks {want}: {md}");
        }
    }
}
