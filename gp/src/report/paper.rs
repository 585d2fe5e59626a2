//! The paper's own Tables 4 and 5, as far as the text of the paper states them:
//! `docs/paper/tables.toml`, compiled into the binary so that a report
//! needs no checkout. A value that text does not give legibly is absent and
//! carries a note saying so; nothing here is guessed.

use serde::Deserialize;

use super::data::TableKind;

/// The data file's text.
const TABLES_TOML: &str = include_str!("../../../docs/paper/tables.toml");

/// Both tables.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTables {
    /// Where the values come from.
    pub source: String,
    /// The paper's J_minPID.
    pub j_min_pid: f64,
    pub table4: PaperTable,
    pub table5: PaperTable,
}

/// One of the paper's tables.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTable {
    pub title: String,
    /// The decade of each count row: d means [10^-(d+1), 10^-d).
    pub decades: Vec<i32>,
    #[serde(default)]
    pub decades_note: Option<String>,
    pub configs: Vec<PaperConfig>,
}

/// One configuration's column.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperConfig {
    pub name: String,
    /// Runs per decade of [`PaperTable::decades`], when the paper's text gives the whole column.
    #[serde(default)]
    pub counts: Option<Vec<u32>>,
    #[serde(default)]
    pub counts_note: Option<String>,
    /// Runs better than J_minPID (row 21 of Table 4, row 10 of Table 5).
    #[serde(default)]
    pub better_than_j_min_pid: Option<u32>,
    #[serde(default)]
    pub mean: Option<f64>,
    #[serde(default)]
    pub mean_note: Option<String>,
    #[serde(default)]
    pub min: Option<f64>,
    /// The significant digits of `min` the text gives, when fewer than the
    /// paper's three (a digit lost in the OCR): the minimum is `min`
    /// rounded down to that many digits.
    #[serde(default)]
    pub min_digits: Option<usize>,
    #[serde(default)]
    pub min_note: Option<String>,
}

impl PaperTables {
    /// The tables compiled into the binary.
    pub fn load() -> PaperTables {
        toml::from_str(TABLES_TOML).expect("docs/paper/tables.toml is checked by a unit test")
    }

    /// The table of `kind`.
    pub fn table(&self, kind: TableKind) -> &PaperTable {
        match kind {
            TableKind::Ideal => &self.table4,
            TableKind::Real => &self.table5,
        }
    }
}

impl PaperTable {
    /// The column of configuration `name`, if the paper has one.
    pub fn config(&self, name: &str) -> Option<&PaperConfig> {
        self.configs.iter().find(|c| c.name == name)
    }

    /// The paper's count for decade `d` of configuration `name`, if the paper's text gives it.
    pub fn count(&self, name: &str, d: i32) -> Option<u32> {
        let counts = self.config(name)?.counts.as_ref()?;
        let row = self.decades.iter().position(|&e| e == d)?;
        counts.get(row).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_data_file_reads_and_its_columns_hold_100_runs() {
        let t = PaperTables::load();
        assert_eq!(t.j_min_pid, crate::sim::pid::PAPER_J);
        assert_eq!(t.table4.configs.len(), 15);
        assert_eq!(t.table5.configs.len(), 12);
        for table in [&t.table4, &t.table5] {
            for c in &table.configs {
                if let Some(counts) = &c.counts {
                    assert_eq!(counts.len(), table.decades.len(), "{}", c.name);
                    assert_eq!(counts.iter().sum::<u32>(), 100, "{}", c.name);
                } else {
                    assert!(c.counts_note.is_some(), "{}: absent without a note", c.name);
                }
                assert!(c.mean.is_some() || c.mean_note.is_some(), "{}", c.name);
                assert!(c.min.is_some() || c.min_note.is_some(), "{}", c.name);
                assert!(c.min_digits.is_none() || c.min.is_some(), "{}", c.name);
                // A minimum lies in the lowest decade its column counts a run in.
                if let (Some(min), Some(counts)) = (c.min, &c.counts) {
                    let deepest = table
                        .decades
                        .iter()
                        .zip(counts)
                        .filter(|(_, n)| **n > 0)
                        .map(|(d, _)| *d)
                        .max()
                        .unwrap();
                    assert_eq!(
                        crate::report::tables::bin(min, false),
                        crate::report::tables::Bin::Decade(deepest),
                        "{}: minimum {min:e}",
                        c.name
                    );
                }
            }
        }
    }

    #[test]
    fn row_21_and_row_10_are_those_of_docs_model_md() {
        let t = PaperTables::load();
        let better = |table: &PaperTable| -> Vec<u32> {
            table
                .configs
                .iter()
                .map(|c| c.better_than_j_min_pid.unwrap())
                .collect()
        };
        assert_eq!(
            better(&t.table4),
            [14, 18, 24, 24, 38, 33, 16, 18, 20, 9, 8, 17, 3, 3, 2]
        );
        assert_eq!(
            better(&t.table5),
            [14, 16, 15, 21, 33, 46, 9, 12, 14, 23, 21, 28]
        );
        assert_eq!(t.table4.config("NA02").unwrap().min, Some(3.94e-22));
        assert_eq!(t.table4.config("F02").unwrap().min, Some(1.03e-21));
        assert_eq!(t.table5.count("NA03b", 9), Some(1));
        // Row 23 read again: the minima whose exponent the decade counts fix.
        let min = |name: &str| {
            let c = t.table4.config(name).unwrap();
            (c.min, c.min_digits)
        };
        assert_eq!(min("NA03"), (Some(1.3e-19), Some(2)));
        assert_eq!(min("NV01"), (Some(6.00e-9), None));
        assert_eq!(min("NV02"), (Some(3.6e-14), Some(2)));
        assert_eq!(min("NAV02"), (Some(1.05e-9), None));
        assert_eq!(min("NAVC02"), (Some(4.6e-7), Some(2)));
        assert_eq!(min("NAV01"), (None, None));
        assert_eq!(t.table5.count("F01a", 1), Some(48));
    }
}
