//! `timeseries.csv`: one row per output time, streamed and flushed per record, so that after a
//! crash every row already written is whole.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A CSV written row by row with a fixed header.
pub struct StreamedCsv {
    path: PathBuf,
    columns: usize,
    writer: BufWriter<File>,
}

impl StreamedCsv {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let mut s = StreamedCsv { path: path.to_path_buf(), columns: header.len(), writer: BufWriter::new(file) };
        s.write_line(&header.join(","))?;
        Ok(s)
    }

    /// Appends one record; every value must be finite (a NaN never reaches an output).
    pub fn append(&mut self, values: &[f64]) -> Result<()> {
        assert_eq!(values.len(), self.columns, "record length matches the header");
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::Runtime(format!("{}: column {} would be {}", self.path.display(), k, values[k])));
        }
        let line = values.iter().map(|&v| format_value(v)).collect::<Vec<_>>().join(",");
        self.write_line(&line)
    }

    /// Appends one record with optional cells: `None` is an empty cell (a value undefined at
    /// this time, e.g. a fit with too few aggregates); a present value must be finite.
    pub fn append_optional(&mut self, values: &[Option<f64>]) -> Result<()> {
        assert_eq!(values.len(), self.columns, "record length matches the header");
        if let Some(k) = values.iter().position(|v| v.is_some_and(|v| !v.is_finite())) {
            return Err(Error::Runtime(format!("{}: column {} would be {:?}", self.path.display(), k, values[k])));
        }
        let line = values.iter().map(|v| v.map(format_value).unwrap_or_default()).collect::<Vec<_>>().join(",");
        self.write_line(&line)
    }

    /// Appends one record of ready-made cells (quoted by the caller where needed).
    pub fn append_cells(&mut self, cells: &[String]) -> Result<()> {
        assert_eq!(cells.len(), self.columns, "record length matches the header");
        self.write_line(&cells.join(","))
    }

    fn write_line(&mut self, line: &str) -> Result<()> {
        writeln!(self.writer, "{line}").and_then(|_| self.writer.flush()).map_err(|e| Error::io(&self.path, e))
    }
}

/// Whole numbers (counts, steps) without a fraction; other values in shortest round-trip form.
pub fn format_value(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 { format!("{}", v as i64) } else { format!("{v:?}") }
}
