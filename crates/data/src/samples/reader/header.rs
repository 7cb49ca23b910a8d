//! The header of a samples file: the delimiter, the column names (`--columns` mappings, each name
//! once), which fields are the voltages (volts or millivolts, units 1..N contiguous), the
//! recognised, the other and the text columns; a [`SampleReader`] positioned at the first row.

use std::io::BufRead;

use super::super::record::{RecordReader, detect_delimiter};
use super::super::{D_TRUE_COLUMN, PHI_TRUE_COLUMN, T_COLUMN};
use super::{Col, ReadOptions, ReadReport, SampleReader};
use crate::error::InputError;

/// The unit number and unit of a voltage column name (lower case): `v{i}_v` or `v{i}_mv`,
/// `i >= 1` without leading zeros.
pub(crate) fn voltage_name(name: &str) -> Option<(usize, bool)> {
    let rest = name.strip_prefix('v')?;
    let (digits, mv) =
        if let Some(d) = rest.strip_suffix("_mv") { (d, true) } else { (rest.strip_suffix("_v")?, false) };
    if digits.is_empty() || digits.starts_with('0') || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((digits.parse().ok()?, mv))
}

impl<R: BufRead> SampleReader<R> {
    /// A reader over a buffered stream: reads and checks the header.
    pub fn new(source: &str, inner: R, opts: &ReadOptions) -> Result<Self, InputError> {
        let mut rec = RecordReader::new(source, inner);
        let err = |key: &str, value: String, allowed: String| InputError::new(source, key, value, allowed);
        let Some((line, header_line)) = rec.next_content_line()? else {
            return Err(err("(header)", "(empty)".into(), "a header row with columns v1_v..vN_v".into()));
        };
        let delimiter = opts.delimiter.unwrap_or_else(|| detect_delimiter(&line));
        rec.set_delimiter(delimiter);
        rec.split_line(&line, header_line)?;
        let header: Vec<String> =
            (0..rec.n_fields()).map(|k| rec.field(k).unwrap_or("").to_string()).collect();
        let lower: Vec<String> = header.iter().map(|h| h.to_ascii_lowercase()).collect();
        let hkey = format!("(header, line {header_line})");
        for (k, name) in lower.iter().enumerate() {
            if !name.is_empty() && lower[..k].contains(name) {
                return Err(err(
                    &hkey,
                    format!("{:?}", header[k]),
                    "each column name once (names are compared ignoring case)".into(),
                ));
            }
        }
        // The name each field is known by: mapped by --columns, or its own (lower case).
        let mut known: Vec<String> = lower.clone();
        for (name, file_col) in &opts.columns {
            let Some(k) = lower.iter().position(|h| h.eq_ignore_ascii_case(file_col)) else {
                return Err(err(
                    "--columns",
                    format!("{name}={file_col}"),
                    format!("a column of the file; its header is {:?}", header.join(",")),
                ));
            };
            if let Some(j) = lower.iter().position(|h| h == name)
                && j != k
            {
                return Err(err(
                    "--columns",
                    format!("{name}={file_col}"),
                    format!("one column per name: the file already has a column `{}`", header[j]),
                ));
            }
            known[k] = name.clone();
        }
        let mut volts: Vec<Option<Col>> = Vec::new();
        let (mut t, mut phi, mut d) = (None, None, None);
        let mut extra = Vec::new();
        let mut text = Vec::new();
        for (k, name) in known.iter().enumerate() {
            let is_time = opts.times.iter().any(|t| t.eq_ignore_ascii_case(name));
            if is_time || opts.text.iter().any(|t| t.eq_ignore_ascii_case(name)) {
                text.push((name.clone(), k, header[k].clone(), is_time));
                continue;
            }
            let col = |allowed| Col { field: k, file_name: header[k].clone(), millivolts: false, allowed };
            if let Some((i, mv)) = voltage_name(name) {
                if volts.len() < i {
                    volts.resize(i, None);
                }
                if let Some(prev) = &volts[i - 1] {
                    return Err(err(
                        &hkey,
                        format!("{}, {}", prev.file_name, header[k]),
                        format!("one voltage column per unit (unit {i} has two)"),
                    ));
                }
                let allowed = if mv { "a finite number (millivolts)" } else { "a finite number (volts)" };
                volts[i - 1] = Some(Col { millivolts: mv, ..col(allowed) });
                continue;
            }
            match name.as_str() {
                T_COLUMN => t = Some(col("a finite number (seconds), greater than the previous row's")),
                PHI_TRUE_COLUMN => phi = Some(col("a finite number (degrees)")),
                D_TRUE_COLUMN => d = Some(col("a finite number (degree of polarization)")),
                _ if name.is_empty() => {}
                _ => {
                    if opts.keep.as_ref().is_none_or(|keep| keep.contains(name)) {
                        extra.push((name.clone(), col("a finite number")));
                    }
                }
            }
        }
        let n_found = volts.iter().flatten().count();
        if n_found < 2 {
            let unitless: Vec<&str> = header
                .iter()
                .zip(&known)
                .filter(|(_, n)| {
                    n.strip_prefix('v')
                        .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
                })
                .map(|(h, _)| h.as_str())
                .collect();
            let hint = if unitless.is_empty() {
                String::new()
            } else {
                format!(
                    "; {} look like voltages without a unit: rename them v1_v (volts) or v1_mv (millivolts), \
                     or map them with --columns v1_v={}",
                    unitless.join(", "),
                    unitless[0]
                )
            };
            return Err(err(
                &hkey,
                format!("{:?}", header.join(",")),
                format!(
                    "voltage columns v1_v..vN_v (volts) or v1_mv..vN_mv (millivolts) with N >= 2, names \
                     compared ignoring case (found {n_found}){hint}"
                ),
            ));
        }
        if let Some(missing) = volts.iter().position(Option::is_none) {
            let found: Vec<&str> = volts.iter().flatten().map(|c| c.file_name.as_str()).collect();
            return Err(err(
                &hkey,
                found.join(","),
                format!(
                    "contiguous voltage columns v1..v{}; unit {} (v{}_v or v{}_mv) is missing",
                    volts.len(),
                    missing + 1,
                    missing + 1,
                    missing + 1
                ),
            ));
        }
        let volts: Vec<Col> = volts.into_iter().flatten().collect();
        let report = ReadReport { header_line, delimiter, ..Default::default() };
        let n_extra = extra.len();
        let strict: Vec<Col> = volts
            .iter()
            .chain(&t)
            .chain(&phi)
            .chain(&d)
            .chain(extra.iter().filter(|_| opts.keep.is_some()).map(|(_, c)| c))
            .cloned()
            .collect();
        let t_pos = t.as_ref().map(|_| volts.len());
        Ok(Self {
            strict,
            t_pos,
            text,
            row_text: Vec::new(),
            source: source.to_string(),
            rec,
            opts: opts.clone(),
            header,
            volts,
            t,
            phi,
            d,
            extra,
            lenient_bad: vec![None; n_extra],
            last_t: None,
            report,
            failed: false,
            done: false,
            row_cells: Vec::new(),
        })
    }
}
