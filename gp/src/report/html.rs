//! The report as one self-contained HTML page: the experiment's
//! definition and provenance, the tables, every figure as inline SVG (read
//! from the written `.svg` files), each with a caption saying what the
//! paper reported and what this experiment gave. No script, no network.

use std::fmt::Write as _;
use std::path::Path;

use super::champions::Champion;
use super::data::{Loaded, PageFigure, Provenance};
use super::tables::{Table, format_j};

/// Everything the page shows.
#[derive(Debug)]
pub struct Page<'a> {
    pub experiment: &'a Loaded,
    pub provenance: &'a Provenance,
    pub tables: &'a [(Table, String)],
    pub figures: &'a [PageFigure],
    /// `None`: the section was skipped (`--no-champions`).
    pub champions: Option<&'a [Champion]>,
}

/// Escapes text for HTML.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A table cell's text as HTML whose numbers never break across lines
/// (a decade label, `1e6 + 4.3e-9` or `1.03e-21` broken mid-number
/// misreads, and a browser breaks after a hyphen as readily as at a
/// space): the text may break only between its parts, before a `(`, after
/// a `…` and after a comma that ends a phrase (`p 0.008, q 0.17`, not the
/// `1e-7, 1e-6` of a decade); each part that could break otherwise is kept
/// whole by a `nw` span.
pub(crate) fn cell_text(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut parts = vec![String::new()];
    for (i, &c) in chars.iter().enumerate() {
        let before = i.checked_sub(1).map(|j| chars[j]);
        let after = chars.get(i + 1).copied();
        let breaks = c == ' '
            && (after == Some('(')
                || before == Some('…')
                || (before == Some(',') && after.is_some_and(char::is_alphabetic)));
        if breaks {
            parts.push(String::new());
        } else if let Some(part) = parts.last_mut() {
            part.push(c);
        }
    }
    parts
        .iter()
        .map(|p| unbroken(p))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Prose as HTML whose numbers never break: each word holding a digit and
/// a hyphen (`1.03e-21`, `[1e-7,`) is kept whole by a `nw` span.
pub(crate) fn prose(text: &str) -> String {
    text.split(' ')
        .map(|word| {
            if word.contains('-') && word.chars().any(|c| c.is_ascii_digit()) {
                unbroken(word)
            } else {
                escape(word)
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// `text` escaped, in a `nw` span when a line could break inside it.
fn unbroken(text: &str) -> String {
    if text.contains([' ', '-']) {
        format!("<span class=\"nw\">{}</span>", escape(text))
    } else {
        escape(text)
    }
}

/// The SVG element of a written figure, without an XML prolog.
fn inline_svg(path: &Path) -> std::io::Result<String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| crate::runs::atomic_file::naming_path(e, "read", path))?;
    Ok(match text.find("<svg") {
        Some(start) => text[start..].to_string(),
        None => text,
    })
}

/// The page's style; a table wider than the window scrolls.
pub(crate) const STYLE: &str = "body{font-family:sans-serif;max-width:1500px;margin:1em auto;padding:0 1em;color:#222;line-height:1.4}\
table{border-collapse:collapse;margin:0.5em 0;font-size:0.9em;display:block;overflow-x:auto;max-width:100%}\
td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}\
th:first-child,td:first-child{text-align:left}\
tr.paper td{color:#555;font-style:italic}\
figure{margin:1.5em 0;border-top:1px solid #ddd;padding-top:0.5em}\
figure svg{max-width:100%;height:auto}\
figcaption{max-width:70em}\
pre{background:#f6f6f6;padding:0.5em;overflow-x:auto;white-space:pre-wrap;word-break:break-all}\
.missing{color:#a00}\
.nw{white-space:nowrap}";

impl Page<'_> {
    /// The page's HTML.
    pub fn render(&self) -> std::io::Result<String> {
        let mut h = String::new();
        let e = self.experiment;
        let (finished, total) = e.counts();
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>servogp report: {}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
            escape(&e.root.display().to_string())
        );
        let _ = writeln!(
            h,
            "<h1>servogp report: {}</h1>",
            escape(&e.root.display().to_string())
        );
        let _ = writeln!(
            h,
            "<p>A rerun of the method of Bożek, “Discovering Stick-Slip-Resistant Servo Control Algorithm Using Genetic Programming”, Sensors 2022, under the fully specified model of docs/model.md. The paper's numbers come from its own simulation: they are a reference, not values this model is tuned to (docs/model.md §10.3).</p>"
        );
        if finished < total {
            let _ = writeln!(
                h,
                "<p class=\"missing\" id=\"partial\"><strong>Partial experiment:</strong> {finished} of {total} runs have finished; {} are missing (in flight or not started). Every table and figure counts only the finished runs.</p>",
                total - finished
            );
        }
        self.definition(&mut h);
        h.push_str("<h2>Tables</h2>\n");
        for (table, caption) in self.tables {
            table_html(&mut h, table, caption);
        }
        h.push_str("<h2>Figures</h2>\n");
        for f in self.figures {
            figure_html(&mut h, f)?;
        }
        h.push_str("<h2 id=\"champions\">Champions</h2>\n");
        match self.champions {
            None => h.push_str("<p>Skipped (<code>--no-champions</code>).</p>\n"),
            Some([]) => h.push_str("<p>No finished run with a finite J.</p>\n"),
            Some(champions) => {
                for c in champions {
                    champion_html(&mut h, c)?;
                }
            }
        }
        h.push_str("</body>\n</html>\n");
        Ok(h)
    }

    fn definition(&self, h: &mut String) {
        let e = self.experiment;
        let d = &e.definition;
        let p = self.provenance;
        let (finished, total) = e.counts();
        h.push_str("<h2 id=\"definition\">Experiment</h2>\n<ul>\n");
        let _ = writeln!(
            h,
            "<li>{} configurations × {} repetitions = {total} runs; {finished} finished. Experiment seed {} (run seeds derive from it, the configuration and the repetition).</li>",
            d.configs.len(),
            d.reps,
            d.seed
        );
        let unknown = || "unknown".to_string();
        let _ = writeln!(
            h,
            "<li>Commit of the git checkout holding the experiment (when there is one): {}. The runs were written at: {}. Written by: {}.</li>",
            escape(&p.commit.clone().unwrap_or_else(unknown)),
            escape(&p.run_commits.describe()),
            escape(&if p.tools.is_empty() {
                unknown()
            } else {
                p.tools.join(", ")
            })
        );
        let _ = writeln!(
            h,
            "<li>Machine of this report: CPU {}, {} threads. Each run's own threads and wall time are in its run.json and the timing figure.</li>",
            escape(&p.cpu.clone().unwrap_or_else(unknown)),
            p.threads.map_or_else(unknown, |t| t.to_string())
        );
        h.push_str("</ul>\n<table id=\"configurations\">\n<tr><th>configuration</th><th>terminals</th><th>sensor</th><th>population</th><th>generations</th><th>mutation</th><th>penalty</th><th>finished</th><th>in flight</th><th>not started</th></tr>\n");
        for c in &e.configs {
            let g = &c.config.gp;
            let s = &c.config.servo;
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                escape(&c.config.name),
                escape(
                    &g.terminals
                        .iter()
                        .map(|t| t.name())
                        .collect::<Vec<_>>()
                        .join(" ")
                ),
                s.sensor.kind.name(),
                g.population,
                g.generations,
                g.mutation_prob,
                if s.fitness.penalty_enabled {
                    "on"
                } else {
                    "off"
                },
                c.finished.len(),
                c.in_flight,
                c.pending
            );
        }
        h.push_str("</table>\n");
    }
}

fn table_html(h: &mut String, table: &Table, caption: &str) {
    let stem = format!("table{}", table.kind.number());
    let _ = writeln!(
        h,
        "<section id=\"{stem}\">\n<h3>{}</h3>\n<p>{}</p>\n<p>Files: <a href=\"{stem}.md\">{stem}.md</a>, <a href=\"{stem}.csv\">{stem}.csv</a>, <a href=\"{stem}.json\">{stem}.json</a>.</p>",
        escape(&table.heading()),
        prose(caption)
    );
    h.push_str("<table>\n<tr><th>row</th>");
    for c in &table.columns {
        let _ = write!(h, "<th>{}</th>", escape(&c.name));
    }
    h.push_str("</tr>\n");
    for row in table.rows() {
        let class = if row.key.starts_with("paper_") {
            " class=\"paper\""
        } else {
            ""
        };
        let _ = write!(h, "<tr{class}><td>{}</td>", cell_text(&row.label));
        for cell in &row.cells {
            let _ = write!(h, "<td>{}</td>", cell_text(&cell.text()));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n<ul>\n");
    for note in table.notes() {
        let _ = writeln!(h, "<li>{}</li>", prose(&note));
    }
    h.push_str("</ul>\n</section>\n");
}

pub(crate) fn figure_html(h: &mut String, f: &PageFigure) -> std::io::Result<()> {
    let svg = f.svg.as_path();
    let png = svg.with_extension("png");
    let name = |p: &Path| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let relative = |p: &Path| {
        // Champion figures sit one folder down; keep that folder in the link.
        let parent = p
            .parent()
            .and_then(|d| d.file_name())
            .map(|d| d.to_string_lossy().into_owned());
        match parent {
            Some(d) if d.starts_with("champion-") => format!("{d}/{}", name(p)),
            _ => name(p),
        }
    };
    let data = f.data.as_deref().map_or(String::new(), |csv| {
        format!(", <a href=\"{}\">data (CSV)</a>", escape(&relative(csv)))
    });
    let _ = writeln!(
        h,
        "<figure id=\"{}\">\n<h3>{}</h3>\n{}\n<figcaption>{} <a href=\"{}\">SVG</a>, <a href=\"{}\">PNG</a>{data}.</figcaption>\n</figure>",
        escape(&f.id),
        escape(&f.title),
        inline_svg(svg)?,
        prose(&f.caption),
        escape(&relative(svg)),
        escape(&relative(&png))
    );
    Ok(())
}

fn champion_html(h: &mut String, c: &Champion) -> std::io::Result<()> {
    let _ = writeln!(
        h,
        "<section id=\"champion-{}\">\n<h3>Best run with the {} sensor: {} r{:03}</h3>\n<p>Seed {}, J = {}, found in generation {}, {} nodes; run directory <code>{}</code>. The PID beside it on the learning trajectory has t_s = {} s (the paper's, the PID of Tables 4 and 5).</p>",
        escape(&c.sensor),
        escape(&c.sensor),
        escape(&c.config),
        c.rep,
        c.seed,
        format_j(c.j),
        c.generation,
        c.nodes,
        escape(&c.dir.display().to_string()),
        c.pid_ts
    );
    let _ = writeln!(
        h,
        "<p>{}</p>\n<h4>Simplified form</h4>\n<pre>{}</pre>",
        prose(&c.explanation),
        escape(&c.simplified)
    );
    for f in &c.figures {
        figure_html(h, f)?;
    }
    h.push_str("</section>\n");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_break_between_parts_never_inside_a_number() {
        let nw = |t: &str| format!("<span class=\"nw\">{t}</span>");
        assert_eq!(cell_text("J ∈ [1e-7, 1e-6)"), nw("J ∈ [1e-7, 1e-6)"));
        assert_eq!(cell_text("1e6 + 4.3e-9"), nw("1e6 + 4.3e-9"));
        assert_eq!(cell_text("12"), "12");
        assert_eq!(
            cell_text("3.44e-14 (t_s 0.57 s)"),
            format!("{} {}", nw("3.44e-14"), nw("(t_s 0.57 s)"))
        );
        assert_eq!(
            cell_text("68 % (p 0.048, q 0.28, better)"),
            format!(
                "{} {} {} better)",
                nw("68 %"),
                nw("(p 0.048,"),
                nw("q 0.28,")
            )
        );
        assert_eq!(
            cell_text("2.2e-8 … 1.7e-2"),
            format!("{} {}", nw("2.2e-8 …"), nw("1.7e-2"))
        );
        assert_eq!(cell_text("a < b"), nw("a &lt; b"));
        assert_eq!(
            prose("best NA02 (3.94e-22) and F02 <x>"),
            format!("best NA02 {} and F02 &lt;x&gt;", nw("(3.94e-22)"))
        );
    }
}
