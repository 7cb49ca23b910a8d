//! The streaming samples reader: the header once (`header`), then blocks of rows (`block`) in constant
//! memory, each row parsed and checked (`row`).

mod block;
mod header;
mod row;

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

pub use block::{BadCell, ReadReport, SampleBlock};
pub(crate) use header::voltage_name;

use super::options::{BadRows, ReadOptions};
use super::record::RecordReader;
use crate::error::InputError;

/// How one used column is read.
#[derive(Clone, Debug)]
struct Col {
    /// Field index in the file.
    field: usize,
    /// The name as written in the header.
    file_name: String,
    /// A millivolt column: cells are divided by 1000 (correctly rounded) to give volts.
    millivolts: bool,
    /// What a cell must be, for messages.
    allowed: &'static str,
}

/// The streaming reader of a samples file (see the module docs of [`super`]).
pub struct SampleReader<R> {
    source: String,
    rec: RecordReader<R>,
    opts: ReadOptions,
    header: Vec<String>,
    volts: Vec<Col>,
    t: Option<Col>,
    phi: Option<Col>,
    d: Option<Col>,
    extra: Vec<(String, Col)>,
    /// The columns checked cell by cell, in `row_cells` order: voltages, t, phi, d, strict extras.
    strict: Vec<Col>,
    /// Position of `t_s` in `strict`.
    t_pos: Option<usize>,
    /// Text columns: (name known by, field, name in the file, an RFC 3339 time column).
    text: Vec<(String, usize, String, bool)>,
    row_text: Vec<String>,
    /// Lenient extra columns (keep = None): the first non-numeric cell of each.
    lenient_bad: Vec<Option<(u64, String)>>,
    last_t: Option<(f64, u64)>,
    report: ReadReport,
    /// Under [`BadRows::Error`], set once a bad cell is seen: the rest of the file is only scanned.
    failed: bool,
    done: bool,
    row_cells: Vec<f64>,
}

impl SampleReader<BufReader<std::fs::File>> {
    /// Opens a samples file and reads its header.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, InputError> {
        let source = path.display().to_string();
        let file = std::fs::File::open(path)
            .map_err(|e| InputError::new(&source, "(file)", &source, format!("a readable CSV file ({e})")))?;
        SampleReader::new(&source, BufReader::with_capacity(1 << 16, file), opts)
    }
}

impl<R: Read> SampleReader<BufReader<R>> {
    /// A reader over any byte stream; `source` names it in errors.
    pub fn from_read(source: &str, r: R, opts: &ReadOptions) -> Result<Self, InputError> {
        SampleReader::new(source, BufReader::with_capacity(1 << 16, r), opts)
    }
}

impl<R: BufRead> SampleReader<R> {
    /// Where the samples come from (the file name), for messages.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Number of POL-OP units N.
    pub fn n_units(&self) -> usize {
        self.volts.len()
    }

    /// The header as written (trimmed), in file order.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// True when the file has a `t_s` column (or one mapped to it).
    pub fn has_t(&self) -> bool {
        self.t.is_some()
    }

    /// True when the file has `phi_true_deg`.
    pub fn has_phi_true(&self) -> bool {
        self.phi.is_some()
    }

    /// True when the file has `d_true`.
    pub fn has_d_true(&self) -> bool {
        self.d.is_some()
    }

    /// The kept other columns, by the name they are known by (lower case), in file order; their
    /// values are [`SampleBlock::extra`] in the same order.
    pub fn extra_names(&self) -> Vec<String> {
        self.extra.iter().map(|(n, _)| n.clone()).collect()
    }

    /// The position of a kept other column in [`SampleBlock::extra`] (name compared ignoring case).
    pub fn extra_index(&self, name: &str) -> Option<usize> {
        self.extra.iter().position(|(n, _)| n.eq_ignore_ascii_case(name))
    }

    /// The position of a text column in [`SampleBlock::text`] (name compared ignoring case).
    pub fn text_index(&self, name: &str) -> Option<usize> {
        self.text.iter().position(|(n, ..)| n.eq_ignore_ascii_case(name))
    }

    /// For lenient other columns (`keep = None`): the first non-numeric cell `(line, text)`.
    pub(crate) fn lenient_first_bad(&self) -> &[Option<(u64, String)>] {
        &self.lenient_bad
    }

    /// The report so far.
    pub fn report(&self) -> &ReadReport {
        &self.report
    }

    /// The error for a file with bad cells under [`BadRows::Error`].
    fn bad_rows_error(&self) -> InputError {
        let r = &self.report;
        let first = &r.listed[0];
        let mut allowed = first.allowed.clone();
        if r.bad_cells > 1 {
            allowed.push_str(&format!("; {} bad cells in {} rows:{}", r.bad_cells, r.bad_rows, r.listing()));
        }
        allowed.push_str("\n(--bad-rows skip drops bad rows, --bad-rows report keeps them flagged)");
        InputError::new(
            &self.source,
            format!("line {}, column {}", first.line, first.column),
            format!("{:?}", first.value),
            allowed,
        )
    }

    /// Clears `block` and fills it with up to `max_rows` rows; returns the number read (0 at the
    /// end). Under [`BadRows::Error`] the first bad cell makes the reader scan the rest of the
    /// file and return the error listing every bad cell.
    pub fn read_block(&mut self, block: &mut SampleBlock, max_rows: usize) -> Result<usize, InputError> {
        block.clear();
        let set = |o: &mut Option<Vec<f64>>, present: bool| match (present, o.is_some()) {
            (true, false) => *o = Some(Vec::new()),
            (false, true) => *o = None,
            _ => {}
        };
        set(&mut block.t_s, self.t.is_some());
        set(&mut block.phi_true_deg, self.phi.is_some());
        set(&mut block.d_true, self.d.is_some());
        block.extra.resize(self.extra.len(), Vec::new());
        block.text.resize(self.text.len(), Vec::new());
        let n = self.volts.len();
        while !self.done && block.len() < max_rows.max(1) {
            if !self.rec.next_record()? {
                self.done = true;
                break;
            }
            let good = self.parse_current();
            if !good {
                self.report.bad_rows += 1;
                match self.opts.bad_rows {
                    BadRows::Error => {
                        self.failed = true;
                        continue;
                    }
                    BadRows::Skip => continue,
                    BadRows::Report => {}
                }
            }
            if self.failed {
                continue;
            }
            let cells = &self.row_cells;
            block.voltages_v.extend_from_slice(&cells[..n]);
            let mut k = n;
            for c in [&mut block.t_s, &mut block.phi_true_deg, &mut block.d_true].into_iter().flatten() {
                c.push(cells[k]);
                k += 1;
            }
            for c in block.extra.iter_mut() {
                c.push(cells[k]);
                k += 1;
            }
            for (c, t) in block.text.iter_mut().zip(self.row_text.drain(..)) {
                c.push(t);
            }
            block.lines.push(self.rec.record_line());
            block.bad.push(!good);
            self.report.rows += 1;
        }
        if self.failed && self.done {
            return Err(self.bad_rows_error());
        }
        Ok(block.len())
    }

    /// Reads to the end (if not there yet, discarding rows) and returns the report, or the error
    /// for a file without a row to use (header only, or every row skipped).
    pub fn finish(mut self) -> Result<ReadReport, InputError> {
        let mut scratch = SampleBlock::default();
        while self.read_block(&mut scratch, 1 << 12)? > 0 {}
        self.check_finished()?;
        Ok(self.report)
    }

    /// Like [`SampleReader::finish`] without consuming the reader (for [`super::Samples`]).
    pub(crate) fn check_finished(&self) -> Result<(), InputError> {
        if self.report.rows == 0 {
            let r = &self.report;
            let allowed = if r.bad_rows > 0 {
                format!("at least one good row; all {} rows were skipped:{}", r.bad_rows, r.listing())
            } else {
                format!("at least one data row after the header (line {})", r.header_line)
            };
            return Err(InputError::new(&self.source, "(data)", "no rows", allowed));
        }
        Ok(())
    }
}
