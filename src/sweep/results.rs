//! `results.csv`: one row per finished run, appended and flushed the moment
//! the run finishes, so that a killed sweep loses no finished run.
//!
//! Columns: `run_id`, `status` (`ok` or `failed`), `error` (empty when ok),
//! then one column per axis path (the value as given, strings unquoted), then
//! one column per figure of [`crate::figures::FIGURES`], in its order (empty
//! when the run failed or the figure is not a number). Every record is one line: error messages have their line breaks
//! replaced, so a row cut short by a kill is the last line and is dropped on
//! `--resume`.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Read;
use std::path::{Path, PathBuf};

use super::error::SweepError;
use crate::figures::{Figure, Figures};

/// Name of the results file in a sweep's output folder.
pub const RESULTS_FILE: &str = "results.csv";

/// Columns before the parameters.
pub const FIXED_COLUMNS: [&str; 3] = ["run_id", "status", "error"];

/// Status of a run that finished with metrics.
pub const STATUS_OK: &str = "ok";
/// Status of a run that failed; `error` says why.
pub const STATUS_FAILED: &str = "failed";

/// One row of `results.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Index of the run in the study's expansion.
    pub run_id: usize,
    /// `ok` or `failed`.
    pub status: String,
    /// Why the run failed; empty when ok.
    pub error: String,
    /// One cell per parameter column.
    pub params: Vec<String>,
    /// One cell per metric column (empty when not available).
    pub metrics: Vec<String>,
}

impl Row {
    /// Whether the run finished with metrics.
    pub fn is_ok(&self) -> bool {
        self.status == STATUS_OK
    }

    fn record(&self) -> Vec<String> {
        let mut cells = vec![
            self.run_id.to_string(),
            self.status.clone(),
            one_line(&self.error),
        ];
        cells.extend(self.params.iter().cloned());
        cells.extend(self.metrics.iter().cloned());
        cells
    }
}

/// Replace line breaks so that a record stays on one line.
fn one_line(text: &str) -> String {
    text.replace("\r\n", " | ").replace(['\n', '\r'], " | ")
}

/// A metric value as a cell: shortest exact text, empty for NaN/∞.
pub fn metric_cell(value: Option<f64>) -> String {
    match value {
        Some(x) if x.is_finite() => format!("{x}"),
        _ => String::new(),
    }
}

/// The columns of a results file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// Parameter columns (axis paths).
    pub params: Vec<String>,
    /// Metric columns.
    pub metrics: Vec<String>,
}

impl Header {
    /// Every column name, in file order.
    pub fn columns(&self) -> Vec<String> {
        FIXED_COLUMNS
            .iter()
            .map(|s| s.to_string())
            .chain(self.params.iter().cloned())
            .chain(self.metrics.iter().cloned())
            .collect()
    }

    /// Make a row for `run_id`.
    pub fn row(
        &self,
        run_id: usize,
        params: Vec<String>,
        outcome: &Result<Figures, String>,
    ) -> Row {
        match outcome {
            Ok(metrics) => Row {
                run_id,
                status: STATUS_OK.to_owned(),
                error: String::new(),
                params,
                metrics: self
                    .metrics
                    .iter()
                    .map(|m| metric_cell(Figure::from_name(m).ok().map(|f| metrics.get(f))))
                    .collect(),
            },
            Err(error) => Row {
                run_id,
                status: STATUS_FAILED.to_owned(),
                error: error.clone(),
                params,
                metrics: vec![String::new(); self.metrics.len()],
            },
        }
    }
}

/// A whole results file in memory.
#[derive(Debug, Clone)]
pub struct Results {
    /// Its columns.
    pub header: Header,
    /// Its rows, in file order.
    pub rows: Vec<Row>,
}

impl Results {
    /// Read `path`. The header must start with the fixed columns; a last line
    /// without its line break (a row cut short by a kill) is ignored.
    /// `param_count` says how many columns after the fixed ones are
    /// parameters (the `sweep.json` beside the file has it).
    pub fn read(path: &Path, param_count: usize) -> Result<Results, SweepError> {
        let text = read_complete_lines(path)?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text.as_bytes());
        let csv_err = |source| SweepError::Csv {
            path: path.to_owned(),
            source,
        };
        let columns: Vec<String> = reader
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_owned)
            .collect();
        let bad = |message: String| SweepError::Results {
            path: path.to_owned(),
            message,
        };
        if columns.len() < FIXED_COLUMNS.len() + param_count
            || columns[..FIXED_COLUMNS.len()] != FIXED_COLUMNS
        {
            return Err(bad(format!(
                "the header `{}` is not a results header (expected `run_id,status,error,` \
                 then {param_count} parameter columns and the metrics)",
                columns.join(",")
            )));
        }
        let split = FIXED_COLUMNS.len() + param_count;
        let header = Header {
            params: columns[FIXED_COLUMNS.len()..split].to_vec(),
            metrics: columns[split..].to_vec(),
        };
        let mut rows = Vec::new();
        for (line, record) in reader.records().enumerate() {
            let record = record.map_err(csv_err)?;
            let run_id = record[0].parse::<usize>().map_err(|_| {
                bad(format!(
                    "row {}: run_id `{}` is not a whole number",
                    line + 2,
                    &record[0]
                ))
            })?;
            rows.push(Row {
                run_id,
                status: record[1].to_owned(),
                error: record[2].to_owned(),
                params: record
                    .iter()
                    .take(split)
                    .skip(3)
                    .map(str::to_owned)
                    .collect(),
                metrics: record.iter().skip(split).map(str::to_owned).collect(),
            });
        }
        Ok(Results { header, rows })
    }

    /// Index of a column by name: `(true, i)` for parameter `i`, `(false, i)`
    /// for metric `i`.
    pub fn column(&self, name: &str) -> Option<(bool, usize)> {
        if let Some(i) = self.header.params.iter().position(|p| p == name) {
            return Some((true, i));
        }
        self.header
            .metrics
            .iter()
            .position(|m| m == name)
            .map(|i| (false, i))
    }

    /// The cell of `row` in column `name` (`status`, `error` and `run_id`
    /// included).
    pub fn cell<'a>(&self, row: &'a Row, name: &str) -> Option<std::borrow::Cow<'a, str>> {
        match name {
            "run_id" => Some(row.run_id.to_string().into()),
            "status" => Some(row.status.as_str().into()),
            "error" => Some(row.error.as_str().into()),
            _ => match self.column(name)? {
                (true, i) => row.params.get(i).map(|s| s.as_str().into()),
                (false, i) => row.metrics.get(i).map(|s| s.as_str().into()),
            },
        }
    }

    /// All column names, for "did you mean" messages.
    pub fn column_names(&self) -> Vec<String> {
        self.header.columns()
    }

    /// The last row of each run: an `ok` row wins over a `failed` one, a
    /// later row over an earlier one of the same status. Sorted by run_id.
    pub fn latest_by_run(&self) -> Vec<Row> {
        let mut best: BTreeMap<usize, Row> = BTreeMap::new();
        for row in &self.rows {
            let replace = match best.get(&row.run_id) {
                None => true,
                Some(prev) => row.is_ok() || !prev.is_ok(),
            };
            if replace {
                best.insert(row.run_id, row.clone());
            }
        }
        best.into_values().collect()
    }

    /// Write the whole file to `path` (replacing it).
    pub fn write(&self, path: &Path) -> Result<(), SweepError> {
        let mut writer = ResultsWriter::create(path, &self.header)?;
        for row in &self.rows {
            writer.append(row)?;
        }
        Ok(())
    }
}

/// The text of `path` up to and including its last line break.
fn read_complete_lines(path: &Path) -> Result<String, SweepError> {
    let mut text = String::new();
    File::open(path)
        .and_then(|mut f| f.read_to_string(&mut text))
        .map_err(|source| SweepError::Io {
            path: path.to_owned(),
            source,
        })?;
    match text.rfind('\n') {
        Some(end) => text.truncate(end + 1),
        None => text.clear(),
    }
    Ok(text)
}

/// Appends rows to `results.csv`, flushing after each.
pub struct ResultsWriter {
    path: PathBuf,
    writer: csv::Writer<File>,
}

impl ResultsWriter {
    /// Create (or replace) `path` and write the header.
    pub fn create(path: &Path, header: &Header) -> Result<ResultsWriter, SweepError> {
        let file = File::create(path).map_err(|source| SweepError::Io {
            path: path.to_owned(),
            source,
        })?;
        let mut writer = ResultsWriter {
            path: path.to_owned(),
            writer: csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(file),
        };
        writer.write_record(header.columns())?;
        Ok(writer)
    }

    /// Open an existing results file to append to: check that its header is
    /// `header`, cut off a last line without its line break, and return the
    /// rows already there.
    pub fn resume(path: &Path, header: &Header) -> Result<(ResultsWriter, Vec<Row>), SweepError> {
        let existing = Results::read(path, header.params.len())?;
        if existing.header != *header {
            return Err(SweepError::Results {
                path: path.to_owned(),
                message: format!(
                    "its columns `{}` differ from this sweep's `{}`; resume needs the same \
                     study and metrics (use another --out)",
                    existing.header.columns().join(","),
                    header.columns().join(",")
                ),
            });
        }
        let io = |source| SweepError::Io {
            path: path.to_owned(),
            source,
        };
        let complete = read_complete_lines(path)?.len() as u64;
        let file = OpenOptions::new().write(true).open(path).map_err(io)?;
        file.set_len(complete).map_err(io)?;
        drop(file);
        let file = OpenOptions::new().append(true).open(path).map_err(io)?;
        let writer = ResultsWriter {
            path: path.to_owned(),
            writer: csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(file),
        };
        Ok((writer, existing.rows))
    }

    /// Append one row and flush it to the file.
    pub fn append(&mut self, row: &Row) -> Result<(), SweepError> {
        self.write_record(row.record())
    }

    fn write_record(&mut self, cells: Vec<String>) -> Result<(), SweepError> {
        self.writer
            .write_record(&cells)
            .map_err(|source| SweepError::Csv {
                path: self.path.clone(),
                source,
            })?;
        // csv's flush also flushes the file: the row is with the operating
        // system now, and a kill of the process after this cannot lose it.
        self.writer.flush().map_err(|source| SweepError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "offload-twin-results-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn header() -> Header {
        Header {
            params: vec!["rig.gantry.mode".into()],
            metrics: vec!["mean_offload_n".into(), "mean_power_w".into()],
        }
    }

    /// Figures with `mean_offload_n` set (the others NaN).
    fn offload(value: f64) -> Result<Figures, String> {
        let mut f = Figures::nan();
        f.set(Figure::MeanOffloadN, value);
        Ok(f)
    }

    #[test]
    fn rows_read_back_as_written_and_failures_keep_their_error() {
        let dir = temp_dir("roundtrip");
        let path = dir.join(RESULTS_FILE);
        let h = header();
        let mut w = ResultsWriter::create(&path, &h).unwrap();
        let ok = offload(1.5);
        w.append(&h.row(0, vec!["passive".into()], &ok)).unwrap();
        let failed: Result<Figures, String> = Err("blew up\nat t = 1 s, \"x\"".into());
        w.append(&h.row(1, vec!["operator, slow".into()], &failed))
            .unwrap();
        drop(w);
        let r = Results::read(&path, 1).unwrap();
        assert_eq!(r.header, h);
        assert_eq!(r.rows.len(), 2);
        assert_eq!(r.rows[0].metrics, vec!["1.5", ""]);
        assert!(r.rows[0].is_ok());
        assert_eq!(r.rows[1].status, STATUS_FAILED);
        assert_eq!(r.rows[1].error, "blew up | at t = 1 s, \"x\"");
        assert_eq!(r.rows[1].params, vec!["operator, slow"]);
        assert_eq!(r.cell(&r.rows[0], "mean_offload_n").as_deref(), Some("1.5"));
        assert_eq!(
            r.cell(&r.rows[1], "rig.gantry.mode").as_deref(),
            Some("operator, slow")
        );
    }

    #[test]
    fn resume_drops_a_row_cut_short_and_appends_after_the_last_whole_one() {
        let dir = temp_dir("cut");
        let path = dir.join(RESULTS_FILE);
        let h = header();
        let mut w = ResultsWriter::create(&path, &h).unwrap();
        let ok = offload(2.0);
        w.append(&h.row(0, vec!["passive".into()], &ok)).unwrap();
        drop(w);
        // A kill in the middle of writing row 1.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"1,ok,,motor").unwrap();
        drop(f);
        let (mut w, rows) = ResultsWriter::resume(&path, &h).unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].run_id, 0);
        w.append(&h.row(1, vec!["motorized".into()], &ok)).unwrap();
        drop(w);
        let r = Results::read(&path, 1).unwrap();
        assert_eq!(
            r.rows.iter().map(|r| r.run_id).collect::<Vec<_>>(),
            vec![0, 1]
        );
        assert_eq!(r.rows[1].params, vec!["motorized"]);
    }

    #[test]
    fn resume_refuses_a_file_with_other_columns() {
        let dir = temp_dir("other");
        let path = dir.join(RESULTS_FILE);
        ResultsWriter::create(&path, &header()).unwrap();
        let other = Header {
            params: vec!["rig.mount.mount_height_m".into()],
            metrics: header().metrics,
        };
        let err = ResultsWriter::resume(&path, &other).err().unwrap();
        assert!(err.to_string().contains("differ"), "{err}");
    }

    #[test]
    fn latest_by_run_prefers_ok_then_the_later_row() {
        let h = header();
        let ok = offload(1.0);
        let ok2 = offload(2.0);
        let bad: Result<Figures, String> = Err("x".into());
        let r = Results {
            header: h.clone(),
            rows: vec![
                h.row(3, vec![], &ok),
                h.row(3, vec![], &bad),
                h.row(1, vec![], &bad),
                h.row(2, vec![], &ok),
                h.row(2, vec![], &ok2),
            ],
        };
        let latest = r.latest_by_run();
        assert_eq!(
            latest.iter().map(|r| r.run_id).collect::<Vec<_>>(),
            vec![1, 2, 3]
        );
        assert!(!latest[0].is_ok());
        assert_eq!(latest[1].metrics[0], "2");
        assert!(latest[2].is_ok());
    }
}
