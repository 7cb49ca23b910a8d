//! Pairwise methods: two units solved exactly.
//!
//! * Lambrinos et al. (2000): a constant pair, units 1 and 2.
//! * Zhao et al. (2009): the pair chosen by the input. The rule implemented: **drop the unit whose
//!   output is nearest its extreme**, i.e. use the two units with the smallest `|V_i|` (for N > 3:
//!   the non-degenerate pair minimising `max(|V_i|, |V_j|)`). Why: for a crossed unit
//!   `V_i = atanh(d cos(2phi - 2a_i1)) / ln 10` is extreme where `cos = +-1`, and there
//!   `dV_i/dphi ∝ sin(2phi - 2a_i1) = 0`: the unit is the least sensitive to phi and its error
//!   maps into the largest angle error. `|V_i|` measures that without knowing phi. With the
//!   paper's units at 0/60/120 deg, unit 3 (alpha_31 = 120 deg) is nearest its extreme for phi
//!   within 15 deg of 30 or 120 deg, so Zhao then uses units 1 and 2 exactly as Lambrinos does
//!   (the paper's yellow bands, "20-40 and 105-135 deg", Figure 5).
//!
//! The two rows of eq. (4) are solved by Cramer's rule; the residual is reported over all units.

use crate::geometry::{Trig, cond_2x2, pair_is_degenerate, validate_units, validate_voltages};
use crate::ls::{degree_flags, phi_from_r, ratio, rms_voltage_residual};
use crate::model::PolOpUnit;
use crate::solution::{Solution, SolveError, SolveFlags};

/// Solves units `i` and `j` (0-based) exactly; the residual covers all units.
pub(crate) fn pair_core(trig: &[Trig], ratios: &[f64], i: usize, j: usize) -> Solution {
    let (a11, a12, y1) = trig[i].row(ratios[i]);
    let (a21, a22, y2) = trig[j].row(ratios[j]);
    let det = a11 * a22 - a12 * a21;
    let r1 = (y1 * a22 - y2 * a12) / det;
    let r2 = (a11 * y2 - a21 * y1) / det;
    let condition = cond_2x2(a11, a12, a21, a22);
    if !(det != 0.0 && r1.is_finite() && r2.is_finite()) {
        let mut s = Solution::invalid(SolveFlags::SINGULAR);
        s.condition = condition;
        return s;
    }
    let d = (r1 * r1 + r2 * r2).sqrt();
    Solution {
        phi_rad: phi_from_r(r1, r2),
        d,
        residual: rms_voltage_residual(trig, ratios, r1, r2),
        condition,
        flags: degree_flags(d, condition),
    }
}

/// Solves the pair of units `i`, `j` (0-based) exactly from bias-corrected voltages.
pub fn solve_pair(
    voltages_v: &[f64],
    units: &[PolOpUnit],
    i: usize,
    j: usize,
) -> Result<Solution, SolveError> {
    let trig = validate_units(units)?;
    validate_voltages(voltages_v, units.len())?;
    let n = units.len();
    if i >= n || j >= n || i == j {
        return Err(SolveError::DegenerateGeometry(format!(
            "pair ({}, {}) is not two distinct units of {n}",
            i + 1,
            j + 1
        )));
    }
    if pair_is_degenerate(&trig[i], &trig[j]) {
        return Err(SolveError::DegenerateGeometry(format!(
            "units {} and {} are parallel (or one carries no signal): they cannot determine phi",
            i + 1,
            j + 1
        )));
    }
    let ratios: Vec<f64> = voltages_v.iter().map(|&v| ratio(v)).collect();
    Ok(pair_core(&trig, &ratios, i, j))
}

/// Lambrinos et al. (2000): units 1 and 2, exactly.
pub fn solve_lambrinos(voltages_v: &[f64], units: &[PolOpUnit]) -> Result<Solution, SolveError> {
    solve_pair(voltages_v, units, 0, 1)
}

/// The pair Zhao's rule picks for these voltages (0-based, `i < j`): the non-degenerate pair
/// minimising `max(|V_i|, |V_j|)` (ties: smaller `|V_i| + |V_j|`, then lower indices). For three
/// units this is "drop the unit with the largest |V|".
pub fn zhao_pair(voltages_v: &[f64], units: &[PolOpUnit]) -> Result<(usize, usize), SolveError> {
    let trig = validate_units(units)?;
    validate_voltages(voltages_v, units.len())?;
    zhao_pair_trig(voltages_v, &trig)
}

fn zhao_pair_trig(v: &[f64], trig: &[Trig]) -> Result<(usize, usize), SolveError> {
    let mut best: Option<(f64, f64, usize, usize)> = None;
    for i in 0..v.len() {
        for j in (i + 1)..v.len() {
            if pair_is_degenerate(&trig[i], &trig[j]) {
                continue;
            }
            let key = (v[i].abs().max(v[j].abs()), v[i].abs() + v[j].abs());
            let better = match best {
                None => true,
                Some((m, s, _, _)) => key.0 < m || (key.0 == m && key.1 < s),
            };
            if better {
                best = Some((key.0, key.1, i, j));
            }
        }
    }
    best.map(|(_, _, i, j)| (i, j))
        .ok_or_else(|| SolveError::DegenerateGeometry("no pair of non-parallel units".into()))
}

/// Zhao et al. (2009): the pair of [`zhao_pair`], exactly.
pub fn solve_zhao(voltages_v: &[f64], units: &[PolOpUnit]) -> Result<Solution, SolveError> {
    let trig = validate_units(units)?;
    validate_voltages(voltages_v, units.len())?;
    let (i, j) = zhao_pair_trig(voltages_v, &trig)?;
    let ratios: Vec<f64> = voltages_v.iter().map(|&v| ratio(v)).collect();
    Ok(pair_core(&trig, &ratios, i, j))
}
