//! A comparison as text: per configuration, a table of the median of
//! every metric per variant with its p-value against the baseline, raw and
//! corrected for the number of tests, and a table of the ranges; written as Markdown (`compare.md`) and as one
//! self-contained HTML page with the figures inline (`compare.html`).

use std::fmt::Write as _;

use super::super::data::{PageFigure, Provenance};
use super::super::html::{STYLE, cell_text, escape, figure_html, prose};
use super::comparison::{Comparison, Share, Summary};
use super::metric::Metric;

/// Left-aligned cells for the table of words (directories, settings).
const TEXT_TABLE: &str = "table.text td{text-align:left}";

/// A corrected p-value (q) below this is called a difference in the tables.
pub const SIGNIFICANT: f64 = 0.05;

/// One cell of a text table: its text, and whether it stands out.
#[derive(Clone, Debug, PartialEq)]
struct Cell {
    text: String,
    strong: bool,
}

impl Cell {
    fn plain(text: impl Into<String>) -> Cell {
        Cell {
            text: text.into(),
            strong: false,
        }
    }
}

/// A table that renders as Markdown or HTML.
#[derive(Clone, Debug)]
struct TextTable {
    header: Vec<String>,
    rows: Vec<Vec<Cell>>,
}

impl TextTable {
    fn markdown(&self) -> String {
        let mut out = format!("| {} |\n|", self.header.join(" | "));
        for i in 0..self.header.len() {
            out.push_str(if i == 0 { "---|" } else { "---:|" });
        }
        out.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = row
                .iter()
                .map(|c| {
                    if c.strong {
                        format!("**{}**", c.text)
                    } else {
                        c.text.clone()
                    }
                })
                .collect();
            let _ = writeln!(out, "| {} |", cells.join(" | "));
        }
        out
    }

    fn html(&self, id: &str, class: &str) -> String {
        let mut out = format!("<table id=\"{}\" class=\"{class}\">\n<tr>", escape(id));
        for h in &self.header {
            let _ = write!(out, "<th>{}</th>", escape(h));
        }
        out.push_str("</tr>\n");
        // A table of numbers keeps each number on one line; one of words wraps freely.
        let text = |t: &str| {
            if class == "text" {
                escape(t)
            } else {
                cell_text(t)
            }
        };
        for row in &self.rows {
            out.push_str("<tr>");
            for c in row {
                if c.strong {
                    let _ = write!(out, "<td><strong>{}</strong></td>", text(&c.text));
                } else {
                    let _ = write!(out, "<td>{}</td>", text(&c.text));
                }
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</table>\n");
        out
    }
}

/// A p-value as the tables print it: three decimals below 0.1, where the
/// threshold lies, two above.
pub fn format_p(p: f64) -> String {
    if p < 0.1 {
        format!("{p:.3}")
    } else {
        format!("{p:.2}")
    }
}

/// `better` or `worse` than the baseline's median, by the metric's direction.
fn direction(metric: Metric, median: f64, baseline: f64) -> &'static str {
    let lower = median < baseline;
    if lower != metric.higher_is_better() {
        "better"
    } else {
        "worse"
    }
}

/// The median cell of one summary with its raw p; where that is below
/// [`SIGNIFICANT`], the corrected q and the direction too, and bold only
/// when q is below it as well (a difference that survives the number of tests).
fn median_cell(s: &Summary, baseline: Option<&Summary>) -> Cell {
    let Some(spread) = s.spread else {
        return Cell::plain("–");
    };
    let text = s.metric.format(spread.median);
    match (s.p_vs_baseline, baseline.and_then(|b| b.spread)) {
        (Some(p), Some(b)) if p < SIGNIFICANT && spread.median != b.median => Cell {
            text: format!(
                "{text} (p {}, q {}, {})",
                format_p(p),
                s.q_bh.map_or("–".into(), format_p),
                direction(s.metric, spread.median, b.median)
            ),
            strong: s.q_bh.is_some_and(|q| q < SIGNIFICANT),
        },
        (Some(p), _) => Cell::plain(format!("{text} (p {})", format_p(p))),
        (None, _) => Cell::plain(text),
    }
}

/// The medians and the ranges of one configuration.
fn config_tables(c: &Comparison, config: &str) -> [TextTable; 2] {
    let mut header = vec!["variant".to_string(), "runs".to_string()];
    header.extend(Metric::ALL.iter().map(|m| m.label().to_string()));
    let mut medians = TextTable {
        header: header.clone(),
        rows: Vec::new(),
    };
    let mut ranges = TextTable {
        header,
        rows: Vec::new(),
    };
    for (v, variant) in c.variants.iter().enumerate() {
        let n = c.runs_of(config, v).count();
        if n == 0 {
            continue;
        }
        let mut m_row = vec![Cell::plain(&variant.name), Cell::plain(n.to_string())];
        let mut r_row = m_row.clone();
        for metric in Metric::ALL {
            let s = c
                .summary(config, v, metric)
                .expect("a cell with runs has summaries");
            m_row.push(median_cell(s, c.summary(config, 0, metric)));
            r_row.push(Cell::plain(s.spread.map_or("–".into(), |sp| {
                format!("{} … {}", metric.format(sp.min), metric.format(sp.max))
            })));
        }
        medians.rows.push(m_row);
        ranges.rows.push(r_row);
    }
    if let Some(pid) = c.pid_of(config) {
        let mut row = vec![Cell::plain("PID, t_s = 0.57 s"), Cell::plain("")];
        for metric in Metric::ALL {
            let v = metric
                .of_cases(&pid.cases, &c.slope_factors)
                .unwrap_or(f64::NAN);
            row.push(Cell::plain(metric.format(v)));
        }
        medians.rows.push(row);
    }
    [medians, ranges]
}

/// The smallest two-sided p of an exact rank-sum test between the smallest
/// variant cell and its baseline cell (complete separation), if any test was made.
fn smallest_p(c: &Comparison) -> Option<f64> {
    c.summaries
        .iter()
        .filter(|s| s.p_vs_baseline.is_some())
        .filter_map(|s| {
            let n = c.runs_of(&s.config, s.variant).count();
            let m = c.runs_of(&s.config, 0).count();
            let a: Vec<f64> = (0..n).map(|i| i as f64).collect();
            let b: Vec<f64> = (0..m).map(|i| (n + i) as f64).collect();
            super::stats::rank_sum_p(&a, &b)
        })
        .min_by(f64::total_cmp)
}

/// What every number means, for the Markdown and the page alike.
fn method(c: &Comparison) -> Vec<String> {
    let [tests, raw, q, h] = c.tests_below(SIGNIFICANT);
    let (lo, hi) = (
        c.slope_factors.first().copied().unwrap_or(f64::NAN),
        c.slope_factors.last().copied().unwrap_or(f64::NAN),
    );
    vec![
        format!(
            "Every finished run's champion (best.sexp, the control as applied) is simulated on its configuration's servo under the paper's fitness: one trajectory and the zero-crossing penalty (a penalized J is 10⁶ plus the MSE), whatever fitness options the variant trained with. The baseline is {}.",
            c.variants[0].name
        ),
        format!(
            "\"slopes unpenalized\" is the share of {} slopes from {lo} to {hi} times the configured one (log-spaced, the range of `servogp sensitivity`) at which the champion is not penalized, \"slopes ½–2× unpenalized\" the same share among the slopes from half to twice the configured one, and \"worst J, slopes ½–2×\" the largest J among those: small only for a champion that tracks well at every one of them, whereas a controller that barely moves the servo and never changes the sign of u is unpenalized everywhere. The composite trajectories are scored over their whole run.",
            c.slope_factors.len()
        ),
        "D (direction changes of u, hysteresis band 0.1) and Z (zero crossings) are counted on the learning trajectory. \"nodes\" is the champion's size as applied (an odd-symmetric champion holds its evolved tree twice), \"simplified nodes\" the size of its simplified form, which is what is simulated. The wall time is the run's own, on the machine and threads that ran it.".into(),
        format!(
            "Each cell is the median over the runs. p is the two-sided Wilcoxon–Mann–Whitney rank-sum test against the baseline's runs of the same configuration, exact with ties. Where p < {SIGNIFICANT} the cell also gives q, p corrected by Benjamini–Hochberg for the false discovery rate over all {tests} tests of this comparison (summary.csv has Holm's family-wise correction beside it), and whether its median is better or worse; it is bold only when q < {SIGNIFICANT} too. {raw} of the {tests} tests have p < {SIGNIFICANT}, about {chance:.0} would by chance alone when nothing differs; {q} have q < {SIGNIFICANT} and {h} survive Holm's correction.{smallest}",
            smallest = smallest_p(c).map_or(String::new(), |p| format!(
                " The smallest p any of these tests can give (every run of a variant beyond every run of the baseline) is {}.",
                format_p(p)
            )),
            chance = tests as f64 * SIGNIFICANT,
        ),
    ]
}

/// The comparison as Markdown.
pub fn markdown(c: &Comparison) -> String {
    let mut out = format!("# Comparison of {} variants\n\n", c.variants.len());
    out.push_str(&variants_table(c).markdown());
    out.push('\n');
    for line in method(c) {
        let _ = writeln!(out, "{line}\n");
    }
    for note in &c.notes {
        let _ = writeln!(out, "- {note}");
    }
    if !c.notes.is_empty() {
        out.push('\n');
    }
    let _ = writeln!(out, "## {BELOW_HEADING}\n\n{}", below_table(c).markdown());
    for config in &c.configs {
        let [medians, ranges] = config_tables(c, config);
        let _ = writeln!(out, "## {config}: medians\n\n{}", medians.markdown());
        let _ = writeln!(
            out,
            "## {config}: ranges (min … max)\n\n{}",
            ranges.markdown()
        );
    }
    out
}

/// Per configuration and variant (and the paper, where its tables give the
/// count): the runs below the paper's J_minPID with the exact 95 % interval.
fn below_table(c: &Comparison) -> TextTable {
    let mut rows = Vec::new();
    for config in &c.configs {
        for (v, variant) in c.variants.iter().enumerate() {
            if let Some(s) = c.below_j_min_pid(config, v) {
                rows.push(vec![
                    Cell::plain(config),
                    Cell::plain(&variant.name),
                    Cell::plain(s.describe()),
                ]);
            }
        }
        if let Some(s) = Share::paper(config) {
            rows.push(vec![
                Cell::plain(config),
                Cell::plain("the paper"),
                Cell::plain(s.describe()),
            ]);
        }
    }
    TextTable {
        header: ["config", "variant", "runs with J below J_minPID = 9.5e-6"]
            .map(String::from)
            .to_vec(),
        rows,
    }
}

/// The heading of [`below_table`].
const BELOW_HEADING: &str = "Runs below the paper's J_minPID";

/// Each variant: its directory, its changes against the baseline, its runs.
fn variants_table(c: &Comparison) -> TextTable {
    TextTable {
        header: [
            "variant",
            "directory",
            "settings against the baseline",
            "runs finished",
        ]
        .map(String::from)
        .to_vec(),
        rows: c
            .variants
            .iter()
            .enumerate()
            .map(|(v, variant)| {
                let changes = if v == 0 {
                    "(the baseline)".to_string()
                } else if variant.changes.is_empty() {
                    "none".to_string()
                } else {
                    variant.changes.join("; ")
                };
                vec![
                    Cell::plain(&variant.name),
                    Cell::plain(variant.dir.display().to_string()),
                    Cell::plain(changes),
                    Cell::plain(format!("{} of {}", variant.finished, variant.total)),
                ]
            })
            .collect(),
    }
}

/// The comparison as one HTML page with `figures` inline.
pub fn html(
    c: &Comparison,
    provenance: &Provenance,
    figures: &[PageFigure],
) -> std::io::Result<String> {
    let mut h = String::new();
    let title = format!(
        "servogp comparison: {}",
        c.variants
            .iter()
            .map(|v| v.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>{}</title>\n<style>{STYLE}{TEXT_TABLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        escape(&title),
        escape(&title)
    );
    h.push_str("<h2 id=\"variants\">Variants</h2>\n");
    h.push_str(&variants_table(c).html("variants-table", "text"));
    h.push_str("<ul>\n");
    for line in method(c) {
        let _ = writeln!(h, "<li>{}</li>", prose(&line));
    }
    let unknown = || "unknown".to_string();
    let _ = writeln!(
        h,
        "<li>Commit of the checkout {}; runs written at {}, by {}; this page made on CPU {} with {} threads.</li>",
        escape(&provenance.commit.clone().unwrap_or_else(unknown)),
        escape(&provenance.run_commits.describe()),
        escape(&if c.tools.is_empty() {
            unknown()
        } else {
            c.tools.join(", ")
        }),
        escape(&provenance.cpu.clone().unwrap_or_else(unknown)),
        provenance.threads.map_or_else(unknown, |t| t.to_string())
    );
    h.push_str("</ul>\n");
    if !c.notes.is_empty() {
        h.push_str("<ul class=\"missing\" id=\"notes\">\n");
        for note in &c.notes {
            let _ = writeln!(h, "<li>{}</li>", escape(note));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("<h2 id=\"tables\">Tables</h2>\n<p>Files: <a href=\"compare.md\">compare.md</a>, <a href=\"summary.csv\">summary.csv</a>, <a href=\"runs.csv\">runs.csv</a>.</p>\n");
    let _ = writeln!(h, "<h3>{BELOW_HEADING}</h3>");
    h.push_str(&below_table(c).html("below-j-min-pid-table", "text"));
    for config in &c.configs {
        let [medians, ranges] = config_tables(c, config);
        let _ = writeln!(h, "<h3>{}: medians</h3>", escape(config));
        h.push_str(&medians.html(&format!("medians-{config}"), "numbers"));
        let _ = writeln!(h, "<h3>{}: ranges (min … max)</h3>", escape(config));
        h.push_str(&ranges.html(&format!("ranges-{config}"), "numbers"));
    }
    h.push_str("<h2 id=\"figures\">Figures</h2>\n");
    for f in figures {
        figure_html(&mut h, f)?;
    }
    h.push_str("</body>\n</html>\n");
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_print_by_their_kind() {
        assert_eq!(Metric::JLearning.format(4.6e-3), "4.60e-3");
        assert_eq!(Metric::JLearning.format(1e6 + 2.5e-3), "1e6 + 2.5e-3");
        assert_eq!(Metric::SlopeUnpenalized.format(0.287), "29 %");
        assert_eq!(Metric::Nodes.format(228.0), "228");
        assert_eq!(Metric::Nodes.format(228.5), "228.5");
        assert_eq!(Metric::WallS.format(54.71), "54.7");
        assert_eq!(Metric::WallS.format(f64::NAN), "–");
    }

    #[test]
    fn p_values_keep_the_digits_that_decide() {
        assert_eq!(format_p(0.0476), "0.048");
        assert_eq!(format_p(0.0079), "0.008");
        assert_eq!(format_p(0.69), "0.69");
        assert_eq!(format_p(1.0), "1.00");
    }

    #[test]
    fn direction_follows_the_metric() {
        assert_eq!(direction(Metric::JLearning, 1.0, 2.0), "better");
        assert_eq!(direction(Metric::JLearning, 3.0, 2.0), "worse");
        assert_eq!(direction(Metric::SlopeUnpenalized, 0.9, 0.2), "better");
        assert_eq!(direction(Metric::SlopeUnpenalized, 0.1, 0.2), "worse");
    }

    #[test]
    fn tables_render_in_both_forms() {
        let t = TextTable {
            header: vec!["a".into(), "b<".into()],
            rows: vec![vec![
                Cell::plain("x"),
                Cell {
                    text: "1 & 2".into(),
                    strong: true,
                },
            ]],
        };
        assert_eq!(t.markdown(), "| a | b< |\n|---|---:|\n| x | **1 & 2** |\n");
        assert_eq!(
            t.html("t", "numbers"),
            "<table id=\"t\" class=\"numbers\">\n<tr><th>a</th><th>b&lt;</th></tr>\n<tr><td>x</td><td><strong><span class=\"nw\">1 &amp; 2</span></strong></td></tr>\n</table>\n"
        );
    }
}
