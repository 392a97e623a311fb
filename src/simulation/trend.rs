//! The trend of a run (summary.json `trend`, the summary table's `trend` line): the normalized
//! external surface S = external_surface / primary_surface of the run's aggregates against their
//! coordination number C and fractal dimension D_f ([`crate::analysis::trend`]).
//!
//! Rows: `aggregates.csv`, every analysis time, aggregates of at least [`MIN_PARTICLES`]
//! particles (D_f: those with a per-aggregate D_f, i.e. at least
//! [`MIN_PARTICLES_FOR_DIMENSION`]). An aggregate unchanged since the previous analysis (the same
//! n_particles, C and external surface, to the last digit) is counted once. The rows of one
//! aggregate that changed between analyses still count once per analysis, and they are not
//! independent: the intervals and p-values are those of independent rows, narrower than the
//! aggregates alone would give.

use std::collections::HashSet;
use std::path::Path;

use serde::Serialize;

use crate::analysis::fractal::MIN_PARTICLES_FOR_DIMENSION;
use crate::analysis::trend::{Predictor, TrendAgainst, Verdict};
use crate::error::{Error, Result};

/// Smallest aggregate in the trend: C and S of a few particles say little about structure.
pub const MIN_PARTICLES: usize = 10;

/// Why the rows of one aggregate at several times are not independent, in summary.json.
const INDEPENDENCE_NOTE: &str = "rows of one aggregate at several analysis times are not independent (an unchanged aggregate counts once, one that changed once per analysis): intervals and p-values are those of independent rows, narrower than for independent aggregates";

/// The rows of a sweep's final aggregates, in its trend.json.
const FINAL_NOTE: &str = "one row per aggregate, at the final analysis of each sweep point: the rows are distinct aggregates";

/// Which rows of an aggregates table the trend reads.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum TrendRows {
    /// A run's `aggregates.csv`: every analysis time, an aggregate unchanged since the previous
    /// analysis counted once.
    #[default]
    EveryAnalysis,
    /// A sweep's `final_aggregates.csv`: every row is one aggregate (the points' final
    /// analyses), none left out as unchanged.
    OnePerAggregate,
}

/// summary.json `trend`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunTrend {
    pub response: &'static str,
    pub min_particles: usize,
    pub min_particles_fractal_dimension: usize,
    pub analysis_times: usize,
    /// Rows of aggregates.csv read, and left out as unchanged since the previous analysis.
    pub rows_read: usize,
    pub rows_unchanged: usize,
    /// Rows without a surface (`[analysis] surface = false`).
    pub rows_without_surface: usize,
    pub coordination_number: TrendAgainst,
    pub fractal_dimension: TrendAgainst,
    pub confidence_intervals: &'static str,
    pub note: &'static str,
    /// The one line of the summary table.
    pub statement: String,
}

/// One usable row: C, D_f (when defined) and S.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrendRow {
    pub coordination_number: f64,
    pub fractal_dimension: Option<f64>,
    pub normalized_external_surface: f64,
}

impl RunTrend {
    /// The trend of `rows` (read by [`read_trend_rows`], whose `counts` say how) out of
    /// `counts.read`.
    pub fn from_rows(rows: &[TrendRow], counts: RowCounts) -> Self {
        Self::from_columns(&TrendColumns::of(rows), counts)
    }

    /// [`Self::from_rows`] on the rows as columns (for a caller that also draws them).
    pub fn from_columns(columns: &TrendColumns, counts: RowCounts) -> Self {
        let coordination_number = TrendAgainst::new(Predictor::CoordinationNumber, &columns.c, &columns.s);
        let fractal_dimension = TrendAgainst::new(Predictor::FractalDimension, &columns.d, &columns.s_d);
        let statement = if counts.read > 0 && counts.without_surface == counts.read {
            "none: the run did not measure the surface ([analysis] surface = false)".to_string()
        } else {
            // "S ... falls with C: ..." or "S ...: no trend with C ...".
            let joint = if matches!(coordination_number.verdict, Verdict::Falls | Verdict::Rises) { " " } else { ": " };
            format!(
                "S = external / primary surface{joint}{}; {}",
                coordination_number.statement(&format!("aggregates >= {MIN_PARTICLES} particles")),
                fractal_dimension.statement(&format!("with a D_f (>= {MIN_PARTICLES_FOR_DIMENSION} particles)")),
            )
        };
        RunTrend {
            response: "S = external_surface / primary_surface",
            min_particles: MIN_PARTICLES,
            min_particles_fractal_dimension: MIN_PARTICLES_FOR_DIMENSION,
            analysis_times: counts.analysis_times,
            rows_read: counts.read,
            rows_unchanged: counts.unchanged,
            rows_without_surface: counts.without_surface,
            coordination_number,
            fractal_dimension,
            confidence_intervals: "bins: mean +- t(0.975, n - 1) s/sqrt(n); Spearman rho: tanh(atanh(rho) +- 1.96 sqrt(1.06/(n - 3))), p from t = rho sqrt((n - 2)/(1 - rho^2)) on n - 2 degrees of freedom",
            note: match counts.selection {
                TrendRows::EveryAnalysis => INDEPENDENCE_NOTE,
                TrendRows::OnePerAggregate => FINAL_NOTE,
            },
            statement,
        }
    }
}

/// The rows as columns: C with S for every row, D_f with S for the rows that have a D_f.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrendColumns {
    pub c: Vec<f64>,
    pub s: Vec<f64>,
    pub d: Vec<f64>,
    pub s_d: Vec<f64>,
}

impl TrendColumns {
    pub fn of(rows: &[TrendRow]) -> Self {
        let c = rows.iter().map(|r| r.coordination_number).collect();
        let s = rows.iter().map(|r| r.normalized_external_surface).collect();
        let (d, s_d) = rows.iter().filter_map(|r| r.fractal_dimension.map(|d| (d, r.normalized_external_surface))).unzip();
        TrendColumns { c, s, d, s_d }
    }
}

/// How the rows of aggregates.csv were used.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RowCounts {
    /// Which rows were read (the note of the trend says what that means for its intervals).
    pub selection: TrendRows,
    pub analysis_times: usize,
    pub read: usize,
    pub unchanged: usize,
    pub without_surface: usize,
}

/// The rows of an aggregates table (a run's `aggregates.csv`, a sweep's `final_aggregates.csv`)
/// that go into the trend, and the counts.
pub fn read_trend_rows(path: &Path, selection: TrendRows) -> Result<(Vec<TrendRow>, RowCounts)> {
    let table = AggregatesTable::open(path)?;
    let mut rows = TrendRowReader::new(path, selection, &table.headers)?;
    table.for_each(|record| rows.push(record))?;
    Ok(rows.finish())
}

/// An aggregates table (CSV, cells trimmed) opened within the table bound, its header read;
/// errors name the file.
pub struct AggregatesTable<'a> {
    path: &'a Path,
    reader: csv::Reader<crate::files::BoundedReader>,
    pub headers: csv::StringRecord,
}

impl<'a> AggregatesTable<'a> {
    pub fn open(path: &'a Path) -> Result<Self> {
        let file = crate::files::open_bounded(path, crate::files::MAX_TABLE_BYTES, "give an aggregates table (CSV)")?;
        let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(file);
        let headers = reader.headers().map_err(|e| Error::input(path, format!("cannot read the header: {e}")))?.clone();
        Ok(AggregatesTable { path, reader, headers })
    }

    /// Hands every record to `take`, stopping at its first error or a malformed record.
    pub fn for_each(mut self, mut take: impl FnMut(&csv::StringRecord) -> Result<()>) -> Result<()> {
        for record in self.reader.records() {
            take(&record.map_err(|e| Error::input(self.path, format!("malformed CSV: {e}")))?)?;
        }
        Ok(())
    }
}

/// [`read_trend_rows`] record by record, for a caller that reads the table once for several
/// purposes (`crate::simulation::report::read_trend_and_fit`).
pub struct TrendRowReader<'a> {
    path: &'a Path,
    headers: csv::StringRecord,
    /// Columns t_s, n_particles, coordination_number, fractal_dimension, external_surface,
    /// primary_surface.
    columns: [usize; 6],
    selection: TrendRows,
    counts: RowCounts,
    rows: Vec<TrendRow>,
    /// (n_particles, C, external surface) as written, at the previous and the current time.
    previous: HashSet<[String; 3]>,
    current: HashSet<[String; 3]>,
    time: Option<String>,
}

impl<'a> TrendRowReader<'a> {
    /// Errors: a missing column, naming it.
    pub fn new(path: &'a Path, selection: TrendRows, headers: &csv::StringRecord) -> Result<Self> {
        let column = |name: &str| {
            headers.iter().position(|h| h == name).ok_or_else(|| Error::input(path, format!("missing column '{name}'")))
        };
        let columns = [
            column("t_s")?,
            column("n_particles")?,
            column("coordination_number")?,
            column("fractal_dimension")?,
            column("external_surface")?,
            column("primary_surface")?,
        ];
        Ok(TrendRowReader {
            path,
            headers: headers.clone(),
            columns,
            selection,
            counts: RowCounts { selection, ..RowCounts::default() },
            rows: Vec::new(),
            previous: HashSet::new(),
            current: HashSet::new(),
            time: None,
        })
    }

    /// Takes the next record. Errors: a present cell that is not a finite number.
    pub fn push(&mut self, record: &csv::StringRecord) -> Result<()> {
        let [t, n, c, d, e, p] = self.columns;
        self.counts.read += 1;
        let line = self.counts.read + 1;
        let cell = |k: usize| record.get(k).unwrap_or("");
        let (path, headers) = (self.path, &self.headers);
        let number = |k: usize| -> Result<Option<f64>> {
            match cell(k) {
                "" => Ok(None),
                text => match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(Some(v)),
                    _ => Err(Error::input(path, format!("line {line}, column '{}': '{text}' is not a finite number", &headers[k]))),
                },
            }
        };
        if self.time.as_deref() != Some(cell(t)) {
            self.previous = std::mem::take(&mut self.current);
            self.time = Some(cell(t).to_string());
            self.counts.analysis_times += 1;
        }
        let key = [cell(n).to_string(), cell(c).to_string(), cell(e).to_string()];
        let unchanged = self.selection == TrendRows::EveryAnalysis && self.previous.contains(&key);
        self.current.insert(key);
        let (Some(external), Some(primary)) = (number(e)?, number(p)?) else {
            self.counts.without_surface += 1;
            return Ok(());
        };
        let (Some(size), Some(coordination)) = (number(n)?, number(c)?) else { return Ok(()) };
        if size < MIN_PARTICLES as f64 {
            return Ok(());
        }
        if unchanged {
            self.counts.unchanged += 1;
            return Ok(());
        }
        if primary > 0.0 {
            self.rows.push(TrendRow {
                coordination_number: coordination,
                fractal_dimension: number(d)?,
                normalized_external_surface: external / primary,
            });
        }
        Ok(())
    }

    /// The rows that go into the trend, and the counts.
    pub fn finish(self) -> (Vec<TrendRow>, RowCounts) {
        (self.rows, self.counts)
    }
}

/// The trend of the run whose `aggregates.csv` is at `path`.
pub fn run_trend(path: &Path) -> Result<RunTrend> {
    let (rows, counts) = read_trend_rows(path, TrendRows::EveryAnalysis)?;
    Ok(RunTrend::from_rows(&rows, counts))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(rows: &[&str]) -> tempfile::NamedTempFile {
        let mut text = String::from(
            "t_s,aggregate,n_particles,coordination_number,fractal_dimension,external_surface,primary_surface\n",
        );
        for r in rows {
            text.push_str(r);
            text.push('\n');
        }
        let file = tempfile::NamedTempFile::new().unwrap();
        std::fs::write(file.path(), text).unwrap();
        file
    }

    #[test]
    fn small_and_unchanged_aggregates_are_left_out_and_s_is_external_over_primary() {
        let file = table(&[
            "0,0,1,0,,3,3",
            "1,0,12,1.9,,4,12",     // in: S = 1/3
            "1,1,40,2.1,1.5,10,40", // in, with D_f
            "1,2,9,1.8,,5,9",       // too small
            "2,0,12,1.9,,4,12",     // unchanged since t = 1
            "2,1,52,2.3,1.6,12,52", // changed
        ]);
        let (rows, counts) = read_trend_rows(file.path(), TrendRows::EveryAnalysis).unwrap();
        assert_eq!(counts, RowCounts { selection: TrendRows::EveryAnalysis, analysis_times: 3, read: 6, unchanged: 1, without_surface: 0 });
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0], TrendRow { coordination_number: 1.9, fractal_dimension: None, normalized_external_surface: 4.0 / 12.0 });
        assert_eq!(rows[1].fractal_dimension, Some(1.5));
        let trend = RunTrend::from_rows(&rows, counts);
        assert!(
            trend.statement.starts_with("S = external / primary surface: no trend with C claimed: too few aggregates, 3 aggregates >= 10 particles"),
            "{}",
            trend.statement
        );
        assert!(trend.statement.contains("2 with a D_f (>= 30 particles)"), "{}", trend.statement);
    }

    #[test]
    fn a_row_that_returns_after_a_change_counts_again_and_a_bad_cell_is_an_input_error() {
        // Unchanged means unchanged since the previous analysis, not since any earlier one.
        let file = table(&["1,0,12,1.9,,4,12", "2,0,13,2,,4.2,13", "3,0,12,1.9,,4,12"]);
        let (rows, counts) = read_trend_rows(file.path(), TrendRows::EveryAnalysis).unwrap();
        assert_eq!((rows.len(), counts.unchanged), (3, 0));
        let bad = table(&["1,0,12,nan,,4,12"]);
        let err = read_trend_rows(bad.path(), TrendRows::EveryAnalysis).unwrap_err().to_string();
        assert!(err.contains("line 2, column 'coordination_number': 'nan' is not a finite number"), "{err}");
    }

    #[test]
    fn one_row_per_aggregate_keeps_equal_rows_of_different_points() {
        // Two sweep points' final aggregates can be equal to the last digit (small ones often
        // are): as a run's table they would count once, as final aggregates they are two.
        let file = table(&["10,0,12,1.9,,4,12", "10,0,12,1.9,,4,12", "10,1,40,2.1,1.5,10,40"]);
        let (rows, counts) = read_trend_rows(file.path(), TrendRows::OnePerAggregate).unwrap();
        assert_eq!((rows.len(), counts.unchanged, counts.read), (3, 0, 3));
        let trend = RunTrend::from_rows(&rows, counts);
        assert!(trend.note.starts_with("one row per aggregate"), "{}", trend.note);
        let (rows, _) = read_trend_rows(file.path(), TrendRows::EveryAnalysis).unwrap();
        assert_eq!(rows.len(), 3, "one analysis time: nothing is unchanged since a previous one");
    }

    #[test]
    fn a_run_without_surfaces_says_so_rather_than_report_too_few_aggregates() {
        let file = table(&["1,0,12,1.9,,,", "1,1,20,2.0,,,"]);
        let (rows, counts) = read_trend_rows(file.path(), TrendRows::EveryAnalysis).unwrap();
        assert_eq!(counts.without_surface, 2);
        let trend = RunTrend::from_rows(&rows, counts);
        assert!(trend.statement.starts_with("none: the run did not measure the surface"), "{}", trend.statement);
    }
}
