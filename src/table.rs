//! The one table layer of every report: a [`Table`] is a header, one
//! number format per column ([`Num`]) and rows of [`Cell`]s; it renders as
//! Markdown (numbers in their column's format, `-` where there is none) and
//! as CSV (numbers at full precision, nothing where there is none, text
//! quoted where it must be). JSON documents get their provenance from one
//! writer, [`write_json`], under the key `provenance`.
//!
//! Every number format of the reports is here ([`Num`]), so a report's
//! code says which format a column has, never how it is printed.

use std::path::Path;

use serde::Serialize;

use crate::error::Result;
use crate::provenance::Provenance;

/// How a column prints its numbers in Markdown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Num {
    /// `N` decimals; `-` when not finite.
    Fixed(usize),
    /// Rust's shortest round-trip form (`{}`), as CSV prints every number.
    Plain,
    /// As the paper prints a number: up to 3 decimals, trailing zeros and
    /// point trimmed, `-0` as `0`.
    Short,
    /// A p value: 4 decimals, `-` when not finite.
    P,
    /// A p value that says when it is below 0.001: `0.0001 (< 0.001)`.
    PFlagged,
    /// 1 decimal from 10 on, 3 below (the calibration's table).
    Tenths,
    /// By size: 1 decimal from 100 on and for whole numbers, 3 decimals
    /// from 0.01 on (and 0), 4 below (the paper check's `ours`).
    Adaptive,
}

impl Num {
    /// `x` in this format.
    pub fn show(self, x: f64) -> String {
        match self {
            Num::Plain => format!("{x}"),
            _ if !x.is_finite() => "-".into(),
            Num::Fixed(d) => format!("{x:.d$}"),
            Num::Short => short(x),
            Num::P => format!("{x:.4}"),
            Num::PFlagged if x < 0.001 => format!("{x:.4} (< 0.001)"),
            Num::PFlagged => format!("{x:.4}"),
            Num::Tenths if x.abs() >= 10.0 => format!("{x:.1}"),
            Num::Tenths => format!("{x:.3}"),
            Num::Adaptive if x.abs() >= 100.0 || x == x.round() => format!("{x:.1}"),
            Num::Adaptive if x.abs() >= 0.01 || x == 0.0 => format!("{x:.3}"),
            Num::Adaptive => format!("{x:.4}"),
        }
    }

    /// `x` in this format, `-` when there is none.
    pub fn opt(self, x: Option<f64>) -> String {
        x.map_or("-".into(), |v| self.show(v))
    }

    /// `mean (+-std)` in this format.
    pub fn pm(self, mean: f64, std: f64) -> String {
        format!("{} (+-{})", self.show(mean), self.show(std))
    }
}

/// A number as the paper prints it (up to 3 decimals, trimmed).
pub fn short(x: f64) -> String {
    let t = format!("{x:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" {
        "0".into()
    } else {
        t.into()
    }
}

/// One cell of a table.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// Text, printed as it is (quoted in CSV where it must be).
    Text(String),
    /// A number in its column's format (CSV: full precision).
    F64(f64),
    /// An f32 number (CSV: the f32's own shortest form).
    F32(f32),
    /// An integer.
    Int(i128),
    /// No value: `-` in Markdown, empty in CSV.
    None,
}

macro_rules! int_cells {
    ($($t:ty),*) => {$(
        impl From<$t> for Cell {
            fn from(x: $t) -> Cell {
                Cell::Int(x as i128)
            }
        }
    )*};
}
int_cells!(u8, u16, u32, u64, usize, i32, i64);

impl From<f64> for Cell {
    fn from(x: f64) -> Cell {
        Cell::F64(x)
    }
}

impl From<f32> for Cell {
    fn from(x: f32) -> Cell {
        Cell::F32(x)
    }
}

impl From<bool> for Cell {
    fn from(x: bool) -> Cell {
        Cell::Text(x.to_string())
    }
}

impl From<&str> for Cell {
    fn from(x: &str) -> Cell {
        Cell::Text(x.into())
    }
}

impl From<String> for Cell {
    fn from(x: String) -> Cell {
        Cell::Text(x)
    }
}

impl<T: Into<Cell>> From<Option<T>> for Cell {
    fn from(x: Option<T>) -> Cell {
        x.map_or(Cell::None, Into::into)
    }
}

impl Cell {
    fn markdown(&self, fmt: Num) -> String {
        match self {
            Cell::Text(t) => t.clone(),
            Cell::F64(x) => fmt.show(*x),
            Cell::F32(x) if fmt == Num::Plain => format!("{x}"),
            Cell::F32(x) => fmt.show(*x as f64),
            Cell::Int(i) => i.to_string(),
            Cell::None => "-".into(),
        }
    }

    fn csv(&self) -> String {
        match self {
            Cell::Text(t) if t.contains([',', '"', '\n', '\r']) => {
                format!("\"{}\"", t.replace('"', "\"\""))
            }
            Cell::Text(t) => t.clone(),
            Cell::F64(x) => format!("{x}"),
            Cell::F32(x) => format!("{x}"),
            Cell::Int(i) => i.to_string(),
            Cell::None => String::new(),
        }
    }
}

/// A column: its name and how it prints numbers in Markdown.
#[derive(Clone, Debug, PartialEq)]
pub struct Col {
    pub name: String,
    pub num: Num,
}

/// A header, a format per column and rows of cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    cols: Vec<Col>,
    rows: Vec<Vec<Cell>>,
}

impl Table {
    /// A table of columns `(name, format)`.
    pub fn new<S: Into<String>>(cols: impl IntoIterator<Item = (S, Num)>) -> Table {
        Table {
            cols: cols
                .into_iter()
                .map(|(name, num)| Col {
                    name: name.into(),
                    num,
                })
                .collect(),
            rows: Vec::new(),
        }
    }

    /// A table whose every column has format `num`.
    pub fn uniform<S: Into<String>>(names: impl IntoIterator<Item = S>, num: Num) -> Table {
        Table::new(names.into_iter().map(|n| (n, num)))
    }

    /// Appends a row (as many cells as columns: a mismatch is a bug of
    /// the report that builds it).
    pub fn push(&mut self, row: Vec<Cell>) {
        assert_eq!(
            row.len(),
            self.cols.len(),
            "a row of {} cells in a table of {} columns",
            row.len(),
            self.cols.len()
        );
        self.rows.push(row);
    }

    pub fn rows(&self) -> &[Vec<Cell>] {
        &self.rows
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The Markdown table (header, rule, rows; a newline after each).
    pub fn markdown(&self) -> String {
        // `| a | b |`, an empty cell as `| |`
        let line = |cells: Vec<String>| {
            let mut l = String::from("|");
            for c in cells {
                if !c.is_empty() {
                    l.push(' ');
                    l += &c;
                }
                l += " |";
            }
            l + "\n"
        };
        let mut s = line(self.cols.iter().map(|c| c.name.clone()).collect());
        s += &format!("|{}\n", "---|".repeat(self.cols.len()));
        for row in &self.rows {
            s += &line(
                row.iter()
                    .zip(&self.cols)
                    .map(|(c, col)| c.markdown(col.num))
                    .collect(),
            );
        }
        s
    }

    /// The CSV text (header line, then a line per row).
    pub fn csv(&self) -> String {
        let mut s = self
            .cols
            .iter()
            .map(|c| Cell::Text(c.name.clone()).csv())
            .collect::<Vec<_>>()
            .join(",");
        s.push('\n');
        for row in &self.rows {
            s += &row.iter().map(Cell::csv).collect::<Vec<_>>().join(",");
            s.push('\n');
        }
        s
    }
}

/// `v` as a JSON document with `prov` under the key `provenance`.
pub fn with_provenance(v: &impl Serialize, prov: &Provenance) -> serde_json::Value {
    let mut doc = serde_json::to_value(v).expect("a report serialises");
    if let Some(o) = doc.as_object_mut() {
        o.insert(
            "provenance".into(),
            serde_json::to_value(prov).expect("provenance serialises"),
        );
    }
    doc
}

/// The pretty JSON text of `v` with its provenance, and a final newline.
pub fn json_text(v: &impl Serialize, prov: &Provenance) -> String {
    let text = serde_json::to_string_pretty(&with_provenance(v, prov)).expect("serialises");
    format!("{text}\n")
}

/// Writes `v` with its provenance as pretty JSON, atomically.
pub fn write_json(path: &Path, v: &impl Serialize, prov: &Provenance) -> Result<()> {
    crate::io::write_atomic(path, json_text(v, prov).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        let mut t = Table::new([
            ("name", Num::Plain),
            ("P", Num::Fixed(3)),
            ("d", Num::Fixed(2)),
        ]);
        t.push(vec!["a, b".into(), 0.12345.into(), Cell::None]);
        t.push(vec!["c".into(), f64::NAN.into(), Some(1.5f32).into()]);
        t
    }

    #[test]
    fn markdown_uses_each_columns_format_and_dashes_for_none() {
        assert_eq!(
            sample().markdown(),
            "| name | P | d |\n|---|---|---|\n| a, b | 0.123 | - |\n| c | - | 1.50 |\n"
        );
    }

    #[test]
    fn empty_cells_are_one_space_wide() {
        let mut t = Table::uniform(["", "ours"], Num::Plain);
        t.push(vec!["x".into(), "".into()]);
        assert_eq!(t.markdown(), "| | ours |\n|---|---|\n| x | |\n");
    }

    #[test]
    fn csv_keeps_full_precision_and_quotes_text() {
        assert_eq!(sample().csv(), "name,P,d\n\"a, b\",0.12345,\nc,NaN,1.5\n");
    }

    #[test]
    fn number_formats() {
        assert_eq!(Num::Short.show(-0.0001), "0");
        assert_eq!(Num::Short.show(0.1204), "0.12");
        assert_eq!(Num::Short.show(-289.0), "-289");
        assert_eq!(Num::PFlagged.show(0.0001), "0.0001 (< 0.001)");
        assert_eq!(Num::PFlagged.show(0.25), "0.2500");
        assert_eq!(Num::P.show(f64::INFINITY), "-");
        assert_eq!(Num::Adaptive.show(-290.0), "-290.0");
        assert_eq!(Num::Adaptive.show(0.974), "0.974");
        assert_eq!(Num::Adaptive.show(0.0012), "0.0012");
        assert_eq!(Num::Fixed(2).pm(1.234, 0.5), "1.23 (+-0.50)");
        assert_eq!(
            (Num::Tenths.show(16.26), Num::Tenths.show(0.6141)),
            ("16.3".into(), "0.614".into())
        );
        assert_eq!(Num::Fixed(1).opt(None), "-");
    }

    #[test]
    #[should_panic(expected = "a row of 1 cells in a table of 3 columns")]
    fn a_short_row_is_refused() {
        sample().push(vec![1u32.into()]);
    }

    #[test]
    fn json_carries_provenance_under_its_key() {
        let p = Provenance::now("cpu", "test");
        let v = with_provenance(&serde_json::json!({"a": 1}), &p);
        assert_eq!(v["a"], 1);
        assert_eq!(v["provenance"]["backend_used"], "cpu");
    }
}
