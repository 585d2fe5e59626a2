//! Tables 4 and 5 in the paper's form, from the finished runs: per
//! configuration the decade histogram of best-of-run J, the penalized and
//! non-finite runs, the runs better than each PID reference, the mean and
//! the minimum, each beside the paper's own value in a paired row where
//! its text gives one; written as Markdown, CSV and JSON. A run counts as
//! penalized when its record says so ([`crate::runs::run::BestRecord::penalized`]),
//! whatever the penalty was set to.
//!
//! A decade d is [10^-(d+1), 10^-d), bounds included or excluded exactly:
//! the bounds are the doubles nearest to the powers of ten (`1e-6` as
//! written in JSON), and a J is placed by comparing it with them, never by
//! a rounded logarithm alone.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::json;

use crate::figures::csv::{Cell, Table as CsvTable};
use crate::json_float::number_or_null;
use crate::runs::atomic_file::write_atomic;

use super::data::{ConfigRuns, Reference, References, TableKind};
use super::paper::{PaperConfig, PaperTable};

/// The default penalty (docs/model.md §6): [`format_j`] writes a J in
/// [penalty, 2 × penalty) as `1e6 + MSE`. Whether a run *is* penalized is
/// its record's to say, never this number's.
pub const DEFAULT_PENALTY: f64 = 1e6;

/// Where a best-of-run J falls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bin {
    /// J = 0 (an ideal individual).
    Zero,
    /// [10^-(d+1), 10^-d), d = 1 for [0.01, 0.1); J ≥ 0.1 gives d ≤ 0.
    Decade(i32),
    /// The penalty was added to J (the run's record says so).
    Penalized,
    /// J is +∞ or NaN.
    NonFinite,
}

/// 10^e as the double nearest to it (what the literal `1eE` gives).
fn pow10(e: i32) -> f64 {
    format!("1e{e}").parse().expect("1eE is a float literal")
}

/// The bin of a best-of-run `j`, `penalized` as its record says.
pub fn bin(j: f64, penalized: bool) -> Bin {
    if !j.is_finite() {
        return Bin::NonFinite;
    }
    if penalized {
        return Bin::Penalized;
    }
    if j <= 0.0 {
        return Bin::Zero;
    }
    // The logarithm gives a guess; the exact powers of ten decide.
    let mut e = j.log10().floor() as i32;
    while e > -400 && pow10(e) > j {
        e -= 1;
    }
    while pow10(e + 1) <= j {
        e += 1;
    }
    Bin::Decade(-(e + 1))
}

/// The text of decade d: `[1e-7, 1e-6)`.
fn decade_label(d: i32) -> String {
    format!("[1e{}, 1e{})", -(d + 1), -d)
}

/// One configuration's column.
#[derive(Clone, Debug)]
pub struct Column {
    pub name: String,
    /// Finished runs counted.
    pub counted: usize,
    /// Runs not finished (in flight or not started).
    pub missing: usize,
    /// Runs per decade, aligned with [`Table::decades`].
    pub decades: Vec<usize>,
    pub zero: usize,
    pub penalized: usize,
    pub non_finite: usize,
    /// Each reference with the runs strictly below it.
    pub better: Vec<(Reference, usize)>,
    /// Mean of the finite J and how many there are.
    pub mean_finite: Option<f64>,
    pub finite: usize,
    pub min: Option<f64>,
    /// The paper's column, if the paper has this configuration.
    pub paper: Option<PaperConfig>,
}

/// A table of one sensor kind.
#[derive(Clone, Debug)]
pub struct Table {
    pub kind: TableKind,
    /// The decades shown, top row first (lowest d, i.e. highest J, first).
    pub decades: Vec<i32>,
    pub columns: Vec<Column>,
    /// The paper's table (title and notes).
    pub paper: PaperTable,
}

/// The reference keys in the order of the rows, with the row's text.
const REFERENCE_ROWS: [(&str, &str); 5] = [
    ("pid_ts057", "(a) J < our PID at t_s = 0.57 s"),
    ("pid_sweep", "(b) J < our PID sweep minimum"),
    (
        "pid_ts057_nopenalty",
        "(a') J < our PID at t_s = 0.57 s, penalty off",
    ),
    (
        "pid_sweep_nopenalty",
        "(b') J < our PID sweep minimum, penalty off",
    ),
    ("paper_j_min_pid", "(c) J < the paper's J_minPID = 9.5e-6"),
];

impl Table {
    /// The table of `configs` (all of one kind), each compared with the
    /// references of its servo.
    pub fn build(
        kind: TableKind,
        configs: &[&ConfigRuns],
        references: &[References],
        paper: &PaperTable,
    ) -> Table {
        let deepest_default = match kind {
            TableKind::Ideal => 21,
            TableKind::Real => 9,
        };
        let data_decades = configs
            .iter()
            .flat_map(|c| bins(c))
            .filter_map(|b| match b {
                Bin::Decade(d) => Some(d),
                _ => None,
            });
        let (lo, hi) =
            data_decades.fold((1, deepest_default), |(lo, hi), d| (lo.min(d), hi.max(d)));
        let decades: Vec<i32> = (lo..=hi).collect();
        let columns = configs
            .iter()
            .map(|c| {
                let refs = references
                    .iter()
                    .find(|r| r.servo == c.config.servo)
                    .map_or(&[][..], |r| r.list.as_slice());
                column(c, &decades, refs, paper.config(&c.config.name))
            })
            .collect();
        Table {
            kind,
            decades,
            columns,
            paper: paper.clone(),
        }
    }

    /// Whether any run has J = 0 (the row is shown only then).
    fn has_zero(&self) -> bool {
        self.columns.iter().any(|c| c.zero > 0)
    }

    /// The rows: a key (CSV), a label (Markdown, HTML) and one cell per column.
    pub fn rows(&self) -> Vec<Row> {
        let mut rows = Vec::new();
        let mut push =
            |key: String, label: String, cells: Vec<Value>| rows.push(Row { key, label, cells });
        let each =
            |f: &dyn Fn(&Column) -> Value| -> Vec<Value> { self.columns.iter().map(f).collect() };
        push(
            "runs_counted".into(),
            "runs counted (finished)".into(),
            each(&|c| Value::Count(c.counted)),
        );
        push(
            "runs_missing".into(),
            "runs missing (in flight or not started)".into(),
            each(&|c| Value::Count(c.missing)),
        );
        for (i, &d) in self.decades.iter().enumerate() {
            push(
                format!("j_in_1e{}_1e{}", -(d + 1), -d),
                format!("J ∈ {}", decade_label(d)),
                each(&|c| Value::Count(c.decades[i])),
            );
            // The paper's count of the same decade, where its text gives the column.
            let paper = each(&|c| {
                self.paper
                    .count(&c.name, d)
                    .map_or(Value::Absent, |n| Value::Count(n as usize))
            });
            if paper.iter().any(|v| *v != Value::Absent) {
                push(
                    format!("paper_j_in_1e{}_1e{}", -(d + 1), -d),
                    format!("paper: J ∈ {}", decade_label(d)),
                    paper,
                );
            }
        }
        if self.has_zero() {
            push(
                "j_zero".into(),
                "J = 0".into(),
                each(&|c| Value::Count(c.zero)),
            );
        }
        push(
            "penalized".into(),
            "penalized (J includes the penalty)".into(),
            each(&|c| Value::Count(c.penalized)),
        );
        push(
            "non_finite".into(),
            "non-finite J".into(),
            each(&|c| Value::Count(c.non_finite)),
        );
        for (key, label) in REFERENCE_ROWS {
            if !self.columns.iter().any(|c| c.reference(key).is_some()) {
                continue;
            }
            push(
                format!("better_than_{key}"),
                label.into(),
                each(&|c| {
                    c.reference(key)
                        .map_or(Value::Absent, |(_, n)| Value::Count(n))
                }),
            );
            if key == "paper_j_min_pid" {
                push(
                    "paper_better_than_j_min_pid".into(),
                    "paper: J < J_minPID".into(),
                    each(&|c| {
                        c.paper
                            .as_ref()
                            .and_then(|p| p.better_than_j_min_pid)
                            .map_or(Value::Absent, |n| Value::Count(n as usize))
                    }),
                );
            } else {
                push(
                    format!("j_of_{key}"),
                    format!("{} its J", &label[..label.find(')').map_or(0, |i| i + 1)]),
                    each(&|c| {
                        c.reference(key)
                            .map_or(Value::Absent, |(r, _)| Value::J(r.j, r.ts))
                    }),
                );
            }
        }
        push(
            "mean_j_finite".into(),
            "mean J (over the finite J)".into(),
            each(&|c| c.mean_finite.map_or(Value::Absent, |m| Value::J(m, None))),
        );
        push(
            "paper_mean_j".into(),
            "paper: mean J".into(),
            each(&|c| {
                c.paper
                    .as_ref()
                    .and_then(|p| p.mean)
                    .map_or(Value::Absent, |m| Value::J(m, None))
            }),
        );
        push(
            "min_j".into(),
            "minimum J".into(),
            each(&|c| c.min.map_or(Value::Absent, |m| Value::J(m, None))),
        );
        push(
            "paper_min_j".into(),
            "paper: minimum J".into(),
            each(&|c| {
                c.paper
                    .as_ref()
                    .map_or(Value::Absent, |p| match (p.min, p.min_digits) {
                        (Some(m), Some(digits)) => Value::Rounded(m, digits),
                        (Some(m), None) => Value::J(m, None),
                        (None, _) => Value::Absent,
                    })
            }),
        );
        rows
    }

    /// The notes under the table: how it was counted and what the paper's text lacks.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = vec![
            "Decades are [10^-(d+1), 10^-d): a J equal to a power of ten counts in the decade it opens \
             (the paper's first row is closed at 1e-1; here J = 0.1 counts in [1e-1, 1e0))."
                .to_string(),
            "References (a) and (b) are simulated under each configuration's own servo settings \
             (sensor scenario, fitness rules); (c) is the paper's number, from its own model."
                .to_string(),
        ];
        if let Some(n) = &self.paper.decades_note {
            notes.push(format!("Paper: {n}."));
        }
        let unmatched: Vec<String> = self
            .decades
            .iter()
            .filter(|d| !self.paper.decades.contains(d))
            .map(|&d| decade_label(d))
            .collect();
        if !unmatched.is_empty() {
            notes.push(format!(
                "Paper: its table has no row for J ∈ {}, so no paper count stands beside ours there.",
                unmatched.join(", ")
            ));
        }
        for c in &self.columns {
            match &c.paper {
                None => notes.push(format!("{}: the paper has no such configuration.", c.name)),
                Some(p) => {
                    for (what, note) in [
                        ("mean", &p.mean_note),
                        ("minimum", &p.min_note),
                        ("decade counts", &p.counts_note),
                    ] {
                        if let Some(n) = note {
                            notes.push(format!("{} paper {what}: {n}.", c.name));
                        }
                    }
                }
            }
        }
        notes
    }

    /// The table as Markdown, title and notes included.
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "# {}\n", self.heading());
        let _ = write!(out, "| row |");
        for c in &self.columns {
            let _ = write!(out, " {} |", c.name);
        }
        let _ = write!(out, "\n|---|");
        for _ in &self.columns {
            let _ = write!(out, "---:|");
        }
        out.push('\n');
        for row in self.rows() {
            let _ = write!(out, "| {} |", row.label);
            for cell in &row.cells {
                let _ = write!(out, " {} |", cell.text());
            }
            out.push('\n');
        }
        out.push('\n');
        for note in self.notes() {
            let _ = writeln!(out, "- {note}");
        }
        out
    }

    /// The heading: which table, how many runs it counts and misses.
    pub fn heading(&self) -> String {
        let counted: usize = self.columns.iter().map(|c| c.counted).sum();
        let missing: usize = self.columns.iter().map(|c| c.missing).sum();
        format!(
            "Table {} ({} sensors): {} runs counted, {} missing",
            self.kind.number(),
            match self.kind {
                TableKind::Ideal => "ideal",
                TableKind::Real => "real",
            },
            counted,
            missing
        )
    }

    /// The table as CSV: a `row` column of keys, then one column per configuration.
    pub fn csv(&self) -> CsvTable {
        let mut header = vec!["row".to_string()];
        header.extend(self.columns.iter().map(|c| c.name.clone()));
        let mut t = CsvTable::new(&header);
        for row in self.rows() {
            let mut cells = vec![Cell::Text(row.key)];
            cells.extend(row.cells.iter().map(|v| match v {
                Value::Count(n) => Cell::Count(*n as u64),
                Value::J(j, _) | Value::Rounded(j, _) => Cell::Number(*j),
                Value::Absent => Cell::Text(String::new()),
            }));
            t.push(cells);
        }
        t
    }

    /// The table as JSON: per configuration, every count and value by key.
    pub fn json(&self) -> serde_json::Value {
        let rows = self.rows();
        let columns: Vec<serde_json::Value> = self
            .columns
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut fields = serde_json::Map::new();
                fields.insert("config".into(), c.name.clone().into());
                fields.insert("finite_runs".into(), c.finite.into());
                for row in &rows {
                    let v = match &row.cells[i] {
                        Value::Count(n) => json!(n),
                        Value::J(j, _) | Value::Rounded(j, _) => number_or_null(*j),
                        Value::Absent => serde_json::Value::Null,
                    };
                    fields.insert(row.key.clone(), v);
                }
                // The paper's decade counts, where the paper's text gives the whole column.
                let paper_counts = c.paper.as_ref().and_then(|p| p.counts.as_ref()).map(|counts| {
                    self.paper
                        .decades
                        .iter()
                        .zip(counts)
                        .map(|(&d, n)| json!({"d": d, "label": decade_label(d), "runs": n}))
                        .collect::<Vec<_>>()
                });
                fields.insert("paper_counts".into(), json!(paper_counts));
                fields.insert(
                    "references".into(),
                    json!(c.better.iter().map(|(r, n)| json!({"key": r.key, "label": r.label, "j": number_or_null(r.j), "ts": r.ts, "runs_better": n})).collect::<Vec<_>>()),
                );
                serde_json::Value::Object(fields)
            })
            .collect();
        json!({
            "table": self.kind.number(),
            "heading": self.heading(),
            "decades": self.decades.iter().map(|&d| json!({"d": d, "from": pow10(-(d + 1)), "to": pow10(-d), "label": decade_label(d)})).collect::<Vec<_>>(),
            "columns": columns,
            "notes": self.notes(),
            "paper_source": "docs/paper/tables.toml",
        })
    }

    /// Writes `tableN.md`, `tableN.csv` and `tableN.json` in `dir`.
    pub fn write(&self, dir: &Path) -> std::io::Result<[PathBuf; 3]> {
        let stem = format!("table{}", self.kind.number());
        let md = dir.join(format!("{stem}.md"));
        let csv = dir.join(format!("{stem}.csv"));
        let json_path = dir.join(format!("{stem}.json"));
        write_atomic(&md, self.markdown().as_bytes())?;
        self.csv().write(&csv)?;
        let mut text = serde_json::to_string_pretty(&self.json()).map_err(std::io::Error::other)?;
        text.push('\n');
        write_atomic(&json_path, text.as_bytes())?;
        Ok([md, csv, json_path])
    }
}

impl Column {
    /// A reference of this column's servo by key, with its count.
    fn reference(&self, key: &str) -> Option<(&Reference, usize)> {
        self.better
            .iter()
            .find(|(r, _)| r.key == key)
            .map(|(r, n)| (r, *n))
    }
}

/// One row of a table.
#[derive(Clone, Debug)]
pub struct Row {
    pub key: String,
    pub label: String,
    pub cells: Vec<Value>,
}

/// One cell.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Count(usize),
    /// A J, with the PID's settling time when it is a PID's.
    J(f64, Option<f64>),
    /// A J known to this many significant digits only (a paper value partly legible).
    Rounded(f64, usize),
    /// Not given (a paper value its text lacks, a reference this servo has not).
    Absent,
}

impl Value {
    /// The cell as text: counts as integers, J in 3 significant digits.
    pub fn text(&self) -> String {
        match self {
            Value::Count(n) => n.to_string(),
            Value::J(j, None) => format_j(*j),
            Value::J(j, Some(ts)) => format!("{} (t_s {ts} s)", format_j(*j)),
            Value::Rounded(j, digits) => format!("{:.*e}", digits.saturating_sub(1), j),
            Value::Absent => "—".into(),
        }
    }
}

/// A J in 3 significant digits, `inf` when not finite; a penalized J as
/// `1e6 + MSE`, since its MSE would vanish in 3 digits (in 2 digits: next
/// to 10^6 a double keeps the MSE only to about 1e-10).
pub fn format_j(j: f64) -> String {
    if !j.is_finite() {
        "inf".into()
    } else if (DEFAULT_PENALTY..2.0 * DEFAULT_PENALTY).contains(&j) {
        format!("1e6 + {:.1e}", j - DEFAULT_PENALTY)
    } else {
        format!("{j:.2e}")
    }
}

/// The bin of every finished run of `c`, in repetition order.
fn bins(c: &ConfigRuns) -> Vec<Bin> {
    c.finished
        .iter()
        .map(|r| bin(r.record.best.j, r.record.best.penalized()))
        .collect()
}

fn column(
    c: &ConfigRuns,
    decades: &[i32],
    references: &[Reference],
    paper: Option<&PaperConfig>,
) -> Column {
    let js = c.best_js();
    let mut counts = vec![0; decades.len()];
    let (mut zero, mut penalized, mut non_finite) = (0, 0, 0);
    for b in bins(c) {
        match b {
            Bin::Zero => zero += 1,
            Bin::Penalized => penalized += 1,
            Bin::NonFinite => non_finite += 1,
            Bin::Decade(d) => {
                if let Some(i) = decades.iter().position(|&e| e == d) {
                    counts[i] += 1;
                }
            }
        }
    }
    let finite: Vec<f64> = js.iter().copied().filter(|j| j.is_finite()).collect();
    let mean_finite =
        (!finite.is_empty()).then(|| finite.iter().sum::<f64>() / finite.len() as f64);
    let min = js.iter().copied().min_by(f64::total_cmp);
    let better = references
        .iter()
        .map(|r| (r.clone(), js.iter().filter(|&&j| j < r.j).count()))
        .collect();
    Column {
        name: c.config.name.clone(),
        counted: js.len(),
        missing: c.missing(),
        decades: counts,
        zero,
        penalized,
        non_finite,
        better,
        mean_finite,
        finite: finite.len(),
        min,
        paper: paper.cloned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powers_of_ten_open_their_decade() {
        let bin_j = |j| bin(j, false);
        assert_eq!(bin_j(1e-6), Bin::Decade(5));
        assert_eq!(bin_j(f64::from_bits(1e-6f64.to_bits() - 1)), Bin::Decade(6));
        assert_eq!(bin_j(9.999999e-6), Bin::Decade(5));
        assert_eq!(bin_j(1e-22), Bin::Decade(21));
        assert_eq!(bin_j(3.94e-22), Bin::Decade(21));
        assert_eq!(bin_j(0.05), Bin::Decade(1));
        assert_eq!(bin_j(0.1), Bin::Decade(0));
        assert_eq!(bin_j(5.0), Bin::Decade(-1));
        assert_eq!(bin_j(999_999.0), Bin::Decade(-6));
        // Penalized only by the record: an unpenalized J of 1e6 has a decade,
        // a penalized J below 1e6 (another penalty setting) has none.
        assert_eq!(bin_j(1e6), Bin::Decade(-7));
        assert_eq!(bin(1e6 + 4.3e-9, true), Bin::Penalized);
        assert_eq!(bin(5.0 + 4.3e-9, true), Bin::Penalized);
        assert_eq!(bin(f64::INFINITY, true), Bin::NonFinite);
        assert_eq!(bin_j(f64::INFINITY), Bin::NonFinite);
        assert_eq!(bin_j(f64::NAN), Bin::NonFinite);
        assert_eq!(bin_j(0.0), Bin::Zero);
        assert_eq!(bin_j(f64::MIN_POSITIVE), Bin::Decade(307));
        assert_eq!(bin_j(5e-324), Bin::Decade(323));
        for e in -300..6 {
            assert_eq!(bin_j(pow10(e)), Bin::Decade(-(e + 1)), "1e{e}");
            let below = f64::from_bits(pow10(e).to_bits() - 1);
            assert_eq!(bin_j(below), Bin::Decade(-e), "just below 1e{e}");
        }
    }

    #[test]
    fn penalized_j_keeps_its_mse_in_text() {
        assert_eq!(
            DEFAULT_PENALTY,
            crate::sim::params::FitnessParams::default().penalty
        );
        assert_eq!(Value::Rounded(1.3e-19, 2).text(), "1.3e-19");
        assert_eq!(Value::Rounded(6.0e-9, 3).text(), "6.00e-9");
        assert_eq!(format_j(1e6 + 4.331e-9), "1e6 + 4.3e-9");
        assert_eq!(format_j(3.44e-14), "3.44e-14");
        assert_eq!(format_j(f64::INFINITY), "inf");
    }

    #[test]
    fn decade_labels_name_their_bounds() {
        assert_eq!(decade_label(5), "[1e-6, 1e-5)");
        assert_eq!(decade_label(0), "[1e-1, 1e0)");
    }
}
