//! One row of a samples file: every used cell parsed and checked (finite numbers, millivolts to
//! volts, increasing times, RFC 3339 time cells), the bad cells noted for the report.

use std::io::BufRead;

use super::{BadCell, SampleReader};

/// What a time cell must be.
fn time_allowed(years: Option<(i32, i32)>) -> String {
    let mut s = "an RFC 3339 date-time with offset, e.g. 2014-06-21T02:00:00Z".to_string();
    if let Some((a, b)) = years {
        s.push_str(&format!(", year {a}..={b}"));
    }
    s
}

/// Whether `text` is an RFC 3339 date-time with offset (and a year in `years`); the error says
/// what is allowed and what the parser found.
fn check_time(text: &str, years: Option<(i32, i32)>) -> Result<(), String> {
    use chrono::Datelike;
    let t = chrono::DateTime::parse_from_rfc3339(text.trim())
        .map_err(|e| format!("{} ({e})", time_allowed(years)))?;
    match years {
        Some((a, b)) if !(a..=b).contains(&t.year()) => Err(time_allowed(years)),
        _ => Ok(()),
    }
}

impl<R: BufRead> SampleReader<R> {
    /// Counts a bad cell and lists it while fewer than [`super::ReadOptions::max_listed`] are.
    fn note_bad(&mut self, line: u64, column: &str, value: &str, allowed: &str) {
        self.report.bad_cells += 1;
        if self.report.listed.len() < self.opts.max_listed {
            self.report.listed.push(BadCell {
                line,
                column: column.to_string(),
                value: value.to_string(),
                allowed: allowed.to_string(),
            });
        }
    }

    /// Parses the current record into `row_cells` (voltages, t, phi, d, extras, NaN where bad);
    /// returns whether the row is good.
    pub(super) fn parse_current(&mut self) -> bool {
        let line = self.rec.record_line();
        let n_fields = self.rec.n_fields();
        self.row_cells.clear();
        let mut good = true;
        if n_fields != self.header.len() {
            good = false;
            let found = format!("{n_fields} cells");
            let allowed =
                format!("{} cells, as in the header (line {})", self.header.len(), self.report.header_line);
            self.note_bad(line, "(row)", &found, &allowed);
        }
        let t_pos = self.t_pos;
        for k in 0..self.strict.len() {
            let c = &self.strict[k];
            let cell = self.rec.field(c.field);
            let v = match cell.map(str::parse::<f64>) {
                Some(Ok(x)) if x.is_finite() => Some(if c.millivolts { x / 1000.0 } else { x }),
                _ => None,
            };
            match v {
                Some(x) if Some(k) == t_pos => {
                    if let Some((prev, prev_line)) = self.last_t
                        && x <= prev
                    {
                        if n_fields == self.header.len() {
                            let allowed = format!(
                                "a time greater than the previous row's {prev} s (line {prev_line}); times must increase"
                            );
                            let (text, name) = (cell.unwrap_or("").to_string(), c.file_name.clone());
                            self.note_bad(line, &name, &text, &allowed);
                        }
                        good = false;
                        self.row_cells.push(f64::NAN);
                    } else {
                        self.row_cells.push(x);
                    }
                }
                Some(x) => self.row_cells.push(x),
                None => {
                    good = false;
                    self.row_cells.push(f64::NAN);
                    if n_fields == self.header.len() {
                        let text = cell.unwrap_or("").to_string();
                        let (mut allowed, name) = (c.allowed.to_string(), c.file_name.clone());
                        if self.report.delimiter != b','
                            && text.contains(',')
                            && text.replace(',', ".").parse::<f64>().is_ok()
                        {
                            allowed.push_str("; a decimal comma is not read as a decimal point");
                        }
                        self.note_bad(line, &name, &text, &allowed);
                    }
                }
            }
        }
        if good && let Some(k) = t_pos {
            self.last_t = Some((self.row_cells[k], line));
        }
        self.row_text.clear();
        for j in 0..self.text.len() {
            let (_, field, ref file_name, is_time) = self.text[j];
            let mut cell = self.rec.field(field).unwrap_or("").to_string();
            let why = if cell.is_empty() {
                Some(if is_time { time_allowed(self.opts.time_years) } else { "a non-empty value".into() })
            } else if is_time {
                check_time(&cell, self.opts.time_years).err()
            } else {
                None
            };
            if let Some(allowed) = why {
                good = false;
                if n_fields == self.header.len() {
                    let name = file_name.clone();
                    self.note_bad(line, &name, &cell, &allowed);
                }
                if is_time {
                    cell.clear();
                }
            }
            self.row_text.push(cell);
        }
        if self.opts.keep.is_none() {
            for (j, (_, c)) in self.extra.iter().enumerate() {
                let cell = self.rec.field(c.field).unwrap_or("");
                match cell.parse::<f64>() {
                    Ok(x) => self.row_cells.push(x),
                    Err(_) => {
                        self.row_cells.push(f64::NAN);
                        if self.lenient_bad[j].is_none() {
                            self.lenient_bad[j] = Some((line, cell.to_string()));
                        }
                    }
                }
            }
        }
        good
    }
}
