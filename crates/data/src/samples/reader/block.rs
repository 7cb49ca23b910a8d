//! What the reader hands out: blocks of rows (column-major, reused between calls) and the report
//! of the rows read and the bad cells found.

/// One bad cell: where it is and what was wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct BadCell {
    /// 1-based line of the file (of the row's first line).
    pub line: u64,
    /// The column as named in the file (`(row)` when the row has the wrong number of cells).
    pub column: String,
    /// The cell as written.
    pub value: String,
    /// What is allowed there.
    pub allowed: String,
}

impl std::fmt::Display for BadCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}, column {}: {:?}: {}", self.line, self.column, self.value, self.allowed)
    }
}

/// What the reader found: rows read, rows with bad cells and the first bad cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadReport {
    /// Rows handed out (bad rows included under [`BadRows::Report`](crate::samples::BadRows::Report)).
    pub rows: u64,
    /// Rows with at least one bad cell (dropped under skip, kept under report).
    pub bad_rows: u64,
    /// Bad cells in all.
    pub bad_cells: u64,
    /// The first bad cells, at most [`ReadOptions::max_listed`](crate::samples::ReadOptions::max_listed).
    pub listed: Vec<BadCell>,
    /// Line of the header.
    pub header_line: u64,
    /// The delimiter used.
    pub delimiter: u8,
}

impl ReadReport {
    /// The listed bad cells, one per line (indented), then `and N more` when some were not listed.
    pub fn listing(&self) -> String {
        let mut s = String::new();
        for c in &self.listed {
            s.push_str(&format!("\n  {c}"));
        }
        let more = self.bad_cells - self.listed.len() as u64;
        if more > 0 {
            s.push_str(&format!("\n  and {more} more"));
        }
        s
    }
}

/// A block of rows, column-major, reused between calls of
/// [`SampleReader::read_block`](crate::samples::SampleReader::read_block).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampleBlock {
    /// Voltages, row-major (`n_units` per row), volts.
    pub voltages_v: Vec<f64>,
    /// `t_s` per row, when the file has it.
    pub t_s: Option<Vec<f64>>,
    /// `phi_true_deg` per row, when the file has it.
    pub phi_true_deg: Option<Vec<f64>>,
    /// `d_true` per row, when the file has it.
    pub d_true: Option<Vec<f64>>,
    /// The kept other columns
    /// ([`SampleReader::extra_names`](crate::samples::SampleReader::extra_names)), one vector each.
    pub extra: Vec<Vec<f64>>,
    /// The text columns ([`ReadOptions::text`](crate::samples::ReadOptions::text),
    /// [`SampleReader::text_index`](crate::samples::SampleReader::text_index)), one vector each.
    pub text: Vec<Vec<String>>,
    /// 1-based file line of each row.
    pub lines: Vec<u64>,
    /// True for a row kept under [`BadRows::Report`](crate::samples::BadRows::Report) with a bad
    /// cell (NaN there).
    pub bad: Vec<bool>,
}

impl SampleBlock {
    /// Rows in the block.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// True when the block has no rows.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// Empties every column, keeping the allocations.
    pub(super) fn clear(&mut self) {
        self.voltages_v.clear();
        for c in [&mut self.t_s, &mut self.phi_true_deg, &mut self.d_true].into_iter().flatten() {
            c.clear();
        }
        self.extra.iter_mut().for_each(Vec::clear);
        self.text.iter_mut().for_each(Vec::clear);
        self.lines.clear();
        self.bad.clear();
    }
}
