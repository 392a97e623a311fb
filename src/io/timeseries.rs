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
    /// Records written after the header (for checkpoints).
    rows: usize,
}

impl StreamedCsv {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let mut s = StreamedCsv { path: path.to_path_buf(), columns: header.len(), writer: BufWriter::new(file), rows: 0 };
        s.write_line(&header.join(","))?;
        s.rows = 0;
        Ok(s)
    }

    /// Reopens `path` for a resumed run: keeps the header (which must be `header`) and the first
    /// `rows` records, drops any later ones (written after the checkpoint, to be written again),
    /// and appends from there.
    pub fn resume(path: &Path, header: &[&str], rows: usize) -> Result<Self> {
        // Read only the header and the records the checkpoint counts: the file may have grown
        // after it (or be something else entirely, such as a device), and is never read whole.
        use std::io::BufRead;
        let mut reader = std::io::BufReader::new(crate::files::open_bounded(
            path,
            crate::files::MAX_TABLE_BYTES,
            "expected the run's own CSV output",
        )?);
        let mut next_line = || -> Result<String> {
            let mut line = String::new();
            reader.read_line(&mut line).map_err(|e| match e.kind() {
                // What the bounded reader refuses (a NUL byte, the bound) is bad input.
                std::io::ErrorKind::InvalidData => Error::input(path, e.to_string()),
                _ => Error::io(path, e),
            })?;
            Ok(line)
        };
        let expected = header.join(",");
        if next_line()?.trim_end() != expected {
            return Err(Error::Runtime(format!("{}: header is not `{expected}`: not this run's file", path.display())));
        }
        let mut kept = String::new();
        for whole in 0..rows {
            let line = next_line()?;
            if !line.ends_with('\n') {
                return Err(Error::Runtime(format!("{}: holds {whole} whole records, the checkpoint counts {rows}", path.display())));
            }
            kept.push_str(&line);
        }
        let keep = format!("{expected}\n{kept}");
        crate::files::write_atomically(path, keep.as_bytes())?;
        let file = std::fs::OpenOptions::new().append(true).open(path).map_err(|e| Error::io(path, e))?;
        Ok(StreamedCsv { path: path.to_path_buf(), columns: header.len(), writer: BufWriter::new(file), rows })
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

    /// Records written after the header.
    pub fn rows(&self) -> usize {
        self.rows
    }

    fn write_line(&mut self, line: &str) -> Result<()> {
        writeln!(self.writer, "{line}").and_then(|_| self.writer.flush()).map_err(|e| Error::io(&self.path, e))?;
        self.rows += 1;
        Ok(())
    }
}

/// Whole numbers (counts, steps) without a fraction; other values in shortest round-trip form.
pub fn format_value(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 { format!("{}", v as i64) } else { format!("{v:?}") }
}
