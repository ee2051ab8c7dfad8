//! What a run records: rows `[time, every Real output of every instance]`, streamed to a
//! CSV file as they come (so nothing computed is lost when the run stops early, and memory
//! does not grow with the duration) and kept in memory for the plots and the library's
//! callers, thinned to at most [`MEMORY_VALUES`] numbers: when the store is full every
//! second row is dropped and from then on only every second recorded row is kept. The last
//! recorded row is always kept.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The most numbers (rows × row length) the in-memory store holds (64 MiB).
pub const MEMORY_VALUES: usize = 1 << 23;

/// An I/O error, with the path and what was being done.
#[derive(Debug, thiserror::Error)]
#[error("cannot {op} {}: {source}", path.display())]
pub struct IoError {
    pub op: &'static str,
    pub path: PathBuf,
    pub source: std::io::Error,
}

impl IoError {
    pub fn new(op: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> IoError {
        let path = path.to_owned();
        move |source| IoError { op, path, source }
    }
}

/// A CSV file being written row by row.
pub struct CsvWriter {
    path: PathBuf,
    out: BufWriter<File>,
    /// The row being formatted (kept, so that a row costs no allocation).
    line: Vec<u8>,
}

impl CsvWriter {
    /// Creates `path` and writes the header `time,<columns>`.
    pub fn create(path: &Path, columns: &[String]) -> Result<CsvWriter, IoError> {
        let file = File::create(path).map_err(IoError::new("create", path))?;
        let mut w = CsvWriter {
            path: path.to_owned(),
            out: BufWriter::with_capacity(1 << 16, file),
            line: Vec::new(),
        };
        let mut header = String::from("time");
        for c in columns {
            header.push(',');
            header.push_str(c);
        }
        header.push('\n');
        w.out.write_all(header.as_bytes()).map_err(IoError::new("write", path))?;
        Ok(w)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one row (numbers in `{:e}` form, [`crate::sci`]).
    pub fn write_row(&mut self, row: &[f64]) -> Result<(), IoError> {
        self.line.clear();
        for (i, &x) in row.iter().enumerate() {
            if i > 0 {
                self.line.push(b',');
            }
            crate::sci::write(&mut self.line, x);
        }
        self.line.push(b'\n');
        self.out.write_all(&self.line).map_err(IoError::new("write", &self.path))
    }

    /// Writes out what is buffered. (The file is not synced to disk: no other file of a
    /// run is, and a commit of the results is a rename that readers see whole, not a
    /// promise that they survive a power cut; the sync cost as much as the run of a short
    /// scenario.)
    pub fn finish(mut self) -> Result<(), IoError> {
        self.out.flush().map_err(IoError::new("write", &self.path))
    }
}

/// The rows of a run: streamed to an optional CSV, thinned in memory.
pub struct Recorder {
    csv: Option<CsvWriter>,
    rows: Vec<Vec<f64>>,
    /// The latest row if the thinning did not keep it.
    tail: Option<Vec<f64>>,
    capacity: usize,
    /// Keep every `stride`-th recorded row.
    stride: u64,
    recorded: u64,
}

impl Recorder {
    /// A recorder of rows `width` long; `csv` receives every row.
    pub fn new(width: usize, csv: Option<CsvWriter>) -> Recorder {
        Recorder {
            csv,
            rows: vec![],
            tail: None,
            capacity: (MEMORY_VALUES / width.max(1)).max(16),
            stride: 1,
            recorded: 0,
        }
    }

    /// Records one row.
    pub fn push(&mut self, row: Vec<f64>) -> Result<(), IoError> {
        if let Some(w) = &mut self.csv {
            w.write_row(&row)?;
        }
        if self.recorded.is_multiple_of(self.stride) {
            if self.rows.len() == self.capacity {
                // Keep rows 0, 2, 4, … (recorded rows 0, 2·stride, …).
                let mut k = 0;
                self.rows.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride *= 2;
            }
            if self.recorded.is_multiple_of(self.stride) {
                self.rows.push(row);
                self.tail = None;
            } else {
                self.tail = Some(row);
            }
        } else {
            self.tail = Some(row);
        }
        self.recorded += 1;
        Ok(())
    }

    /// Rows recorded so far (also those only in the CSV).
    pub fn recorded(&self) -> u64 {
        self.recorded
    }

    /// Flushes the CSV and returns the kept rows (the last recorded row last).
    pub fn finish(mut self) -> (Vec<Vec<f64>>, Result<(), IoError>) {
        if let Some(t) = self.tail.take() {
            self.rows.push(t);
        }
        let flushed = self.csv.map_or(Ok(()), CsvWriter::finish);
        (self.rows, flushed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_memory_store_is_bounded_and_keeps_the_first_and_last_rows() {
        let width = MEMORY_VALUES / 16; // room for 16 rows
        let mut r = Recorder::new(width, None);
        let n = 1000u64;
        for i in 0..n {
            let mut row = vec![0.0; 1];
            row[0] = i as f64;
            r.push(row).unwrap();
        }
        assert_eq!(r.recorded(), n);
        let (rows, ok) = r.finish();
        ok.unwrap();
        assert!(rows.len() <= 17, "{} rows kept", rows.len());
        assert_eq!(rows[0][0], 0.0);
        assert_eq!(rows.last().unwrap()[0], (n - 1) as f64);
        let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        assert!(t.windows(2).all(|w| w[0] < w[1]), "in order: {t:?}");
        // Evenly thinned: every kept row but the last is a multiple of the final stride.
        let stride = t[1] - t[0];
        assert!(t[..t.len() - 1].iter().all(|x| x % stride == 0.0), "{t:?}");
    }

    #[test]
    fn a_short_run_keeps_every_row() {
        let mut r = Recorder::new(3, None);
        for i in 0..100 {
            r.push(vec![i as f64, 1.0, 2.0]).unwrap();
        }
        let (rows, _) = r.finish();
        assert_eq!(rows.len(), 100);
    }
}
