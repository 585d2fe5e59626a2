//! The data beside a figure: columns of numbers as CSV, written atomically.
//!
//! Numbers are written as the shortest text that reads back as the same
//! value ([`crate::sim::CsvNumber`]), so a value read back is the value
//! plotted, bit for bit.

use std::fmt::Write as _;
use std::path::Path;

use crate::runs::atomic_file::write_atomic;

/// A table of named columns, all of one length.
#[derive(Clone, Debug, Default)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column names.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Table {
        Table {
            header: header.iter().map(|h| h.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row of cells (numbers or text), one per column.
    ///
    /// # Panics
    /// If the row's length is not the number of columns (a programming error).
    pub fn push(&mut self, row: Vec<Cell>) {
        assert_eq!(
            row.len(),
            self.header.len(),
            "a row has one cell per column"
        );
        self.rows
            .push(row.into_iter().map(|c| c.to_string()).collect());
    }

    /// The CSV text, header first.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{}", self.header.join(","));
        for row in &self.rows {
            let _ = writeln!(out, "{}", row.join(","));
        }
        out
    }

    /// Writes the CSV to `path` atomically.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.to_csv().as_bytes())
            .map_err(|e| crate::runs::atomic_file::naming_path(e, "write", path))
    }
}

/// One cell: a number (shortest round-trip form) or a word.
#[derive(Clone, Debug)]
pub enum Cell {
    Number(f64),
    Count(u64),
    Text(String),
}

impl std::fmt::Display for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Cell::Number(x) => write!(f, "{}", crate::sim::CsvNumber(*x)),
            Cell::Count(n) => write!(f, "{n}"),
            // Text cells are names the program chose (no commas or quotes).
            Cell::Text(s) => f.write_str(s),
        }
    }
}

impl From<f64> for Cell {
    fn from(x: f64) -> Cell {
        Cell::Number(x)
    }
}

impl From<u32> for Cell {
    fn from(n: u32) -> Cell {
        Cell::Count(n.into())
    }
}

impl From<usize> for Cell {
    fn from(n: usize) -> Cell {
        Cell::Count(n as u64)
    }
}

impl From<bool> for Cell {
    fn from(b: bool) -> Cell {
        Cell::Text(b.to_string())
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Cell {
        Cell::Text(s.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_bit_for_bit_and_tiny_ones_stay_short() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.57,
            2.5e-12,
            -1.764790e-32,
            1e300,
            f64::MIN_POSITIVE,
            1.0 / 3.0,
            123456.789,
        ] {
            let text = Cell::from(x).to_string();
            assert_eq!(
                text.parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{text}"
            );
            assert!(text.len() <= 24, "{text}");
        }
        assert_eq!(Cell::from(2.5e-12).to_string(), "2.5e-12");
        assert_eq!(Cell::from(0.25).to_string(), "0.25");
        assert_eq!(Cell::from(f64::INFINITY).to_string(), "inf");
        let mut t = Table::new(&["a", "b"]);
        t.push(vec![1.0.into(), "x".into()]);
        assert_eq!(t.to_csv(), "a,b\n1,x\n");
    }
}
