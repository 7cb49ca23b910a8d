//! Table 1 of the paper (angle estimation error of each method under B, B+AE, B+AE+N) beside the
//! published values and the tolerances, with the study of the 32 sign patterns of the
//! installation errors.

use skypol_data::CsvTable;
use skypol_solver::Method;

use super::{ErrorModel, ErrorSource, METHODS, ReproConfig, STREAM_TABLE1, Stats, method_stats};

/// One cell group of Table 1: a method under an error source.
#[derive(Clone, Debug, PartialEq)]
pub struct Table1Row {
    /// The method.
    pub method: Method,
    /// The error source.
    pub source: ErrorSource,
    /// Statistics (mean over draws for the noisy source).
    pub stats: Stats,
    /// Standard deviation over draws of each statistic (noisy source only).
    pub spread: Option<Stats>,
    /// Number of draws (1 for the noise-free sources).
    pub draws: usize,
    /// The paper's published values (none for WLS).
    pub paper: Option<Stats>,
}

/// Range over the 32 sign patterns of the installation errors (B+AE) of one method.
#[derive(Clone, Debug, PartialEq)]
pub struct SignSpread {
    /// The method.
    pub method: Method,
    /// Smallest value of each statistic over the patterns (`mean_deg`: the most negative).
    pub min: Stats,
    /// Largest value of each statistic over the patterns.
    pub max: Stats,
}

/// Table 1 reproduced, with the sign-pattern study.
#[derive(Clone, Debug, PartialEq)]
pub struct Table1 {
    /// The configuration it was computed with.
    pub config: ReproConfig,
    /// Rows in the order method x source (Lambrinos, Zhao, LS, WLS; B, B+AE, B+AE+N).
    pub rows: Vec<Table1Row>,
    /// Every sign pattern of the 1-deg installation errors (B+AE, noise-free): `(eps_deg, stats
    /// per method in [`METHODS`] order)`.
    pub sign_patterns: Vec<([f64; 5], Vec<Stats>)>,
    /// Range over the sign patterns, per method.
    pub sign_spread: Vec<SignSpread>,
}

/// Xian et al. 2014, Table 1 ("Angle estimation error of three algorithms with different error
/// inputs"): max |e|, mean and std in degrees for Lambranios \[sic\], Zhao and "Ours" (least squares)
/// under B, B+AE, B+AE+N.
pub fn published_table1(method: Method, source: ErrorSource) -> Option<Stats> {
    let s = |max_abs_deg, mean_deg, std_deg| Some(Stats { max_abs_deg, mean_deg, std_deg });
    use ErrorSource::*;
    match (method, source) {
        (Method::Lambrinos, B) => s(1.07, 0.03, 0.84),
        (Method::Lambrinos, BAe) => s(1.44, -0.21, 0.94),
        (Method::Lambrinos, BAeN) => s(1.60, -0.22, 0.94),
        (Method::Zhao, B) => s(0.64, -0.00, 0.40),
        (Method::Zhao, BAe) => s(1.11, -0.16, 0.44),
        (Method::Zhao, BAeN) => s(1.06, -0.15, 0.46),
        (Method::LeastSquares, B) => s(0.15, 0.00, 0.10),
        (Method::LeastSquares, BAe) => s(0.63, -0.16, 0.20),
        (Method::LeastSquares, BAeN) => s(0.75, -0.15, 0.22),
        (Method::WeightedLeastSquares, _) => None,
    }
}

/// Tolerance of the std of the noise-free rows against the paper (issue 4), degrees.
pub const STD_TOLERANCE_DEG: f64 = 0.04;
/// Tolerance of the LS max |e| of the noise-free rows against the paper (issue 4), degrees.
pub const LS_MAX_TOLERANCE_DEG: f64 = 0.02;

/// Computes Table 1 (and the sign-pattern spread of the B+AE row).
pub fn table1(cfg: &ReproConfig) -> Table1 {
    let mut by_source = Vec::new();
    for source in ErrorSource::ALL {
        let model = ErrorModel::of(source, cfg);
        by_source.push((source, method_stats(cfg, &model, cfg.d, STREAM_TABLE1)));
    }
    let mut rows = Vec::new();
    for (m, &method) in METHODS.iter().enumerate() {
        for (source, stats) in &by_source {
            let (s, spread, draws) = stats[m];
            rows.push(Table1Row {
                method,
                source: *source,
                stats: s,
                spread,
                draws,
                paper: published_table1(method, *source),
            });
        }
    }
    let mut sign_patterns = Vec::new();
    for bits in 0u32..32 {
        let eps: [f64; 5] = std::array::from_fn(|i| if bits >> i & 1 == 1 { -1.0 } else { 1.0 });
        let eps = eps.map(|s| s * cfg.eps_deg.iter().fold(0.0f64, |m, e| m.max(e.abs())));
        let model = ErrorModel::with_eps(ErrorSource::BAe, cfg, eps);
        let stats: Vec<Stats> =
            method_stats(cfg, &model, cfg.d, STREAM_TABLE1).into_iter().map(|x| x.0).collect();
        sign_patterns.push((eps, stats));
    }
    let sign_spread = METHODS
        .iter()
        .enumerate()
        .map(|(m, &method)| {
            let all: Vec<Stats> = sign_patterns.iter().map(|(_, s)| s[m]).collect();
            let f = |g: fn(&Stats) -> f64, pick: fn(f64, f64) -> f64, init: f64| {
                all.iter().map(g).fold(init, pick)
            };
            SignSpread {
                method,
                min: Stats {
                    max_abs_deg: f(|s| s.max_abs_deg, f64::min, f64::INFINITY),
                    mean_deg: f(|s| s.mean_deg, f64::min, f64::INFINITY),
                    std_deg: f(|s| s.std_deg, f64::min, f64::INFINITY),
                },
                max: Stats {
                    max_abs_deg: f(|s| s.max_abs_deg, f64::max, f64::NEG_INFINITY),
                    mean_deg: f(|s| s.mean_deg, f64::max, f64::NEG_INFINITY),
                    std_deg: f(|s| s.std_deg, f64::max, f64::NEG_INFINITY),
                },
            }
        })
        .collect();
    Table1 { config: cfg.clone(), rows, sign_patterns, sign_spread }
}

impl Table1 {
    /// The row of `method` under `source`.
    pub fn row(&self, method: Method, source: ErrorSource) -> Option<&Table1Row> {
        self.rows.iter().find(|r| r.method == method && r.source == source)
    }

    /// Whether a row meets the tolerances (noise-free rows with paper values only):
    /// `Some(true/false)`, `None` when no tolerance applies.
    pub fn within_tolerance(row: &Table1Row) -> Option<bool> {
        let p = row.paper?;
        if row.source == ErrorSource::BAeN {
            return None;
        }
        let mut ok = (row.stats.std_deg - p.std_deg).abs() <= STD_TOLERANCE_DEG;
        if row.method == Method::LeastSquares {
            ok &= (row.stats.max_abs_deg - p.max_abs_deg).abs() <= LS_MAX_TOLERANCE_DEG;
        }
        Some(ok)
    }

    /// CSV: one row per method and source, with the paper's values beside ours (NaN where the
    /// paper has none).
    pub fn csv(&self) -> CsvTable {
        let col = |f: &dyn Fn(&Table1Row) -> f64| self.rows.iter().map(f).collect::<Vec<f64>>();
        let nan = f64::NAN;
        CsvTable::new()
            .with_text("method", self.rows.iter().map(|r| r.method.name().to_string()).collect())
            .with_text("source", self.rows.iter().map(|r| r.source.label().to_string()).collect())
            .with_u64("draws", self.rows.iter().map(|r| r.draws as u64).collect())
            .with_f64("max_abs_err_deg", col(&|r| r.stats.max_abs_deg))
            .with_f64("mean_err_deg", col(&|r| r.stats.mean_deg))
            .with_f64("std_err_deg", col(&|r| r.stats.std_deg))
            .with_f64("max_abs_err_spread_deg", col(&|r| r.spread.map_or(nan, |s| s.max_abs_deg)))
            .with_f64("mean_err_spread_deg", col(&|r| r.spread.map_or(nan, |s| s.mean_deg)))
            .with_f64("std_err_spread_deg", col(&|r| r.spread.map_or(nan, |s| s.std_deg)))
            .with_f64("paper_max_abs_err_deg", col(&|r| r.paper.map_or(nan, |s| s.max_abs_deg)))
            .with_f64("paper_mean_err_deg", col(&|r| r.paper.map_or(nan, |s| s.mean_deg)))
            .with_f64("paper_std_err_deg", col(&|r| r.paper.map_or(nan, |s| s.std_deg)))
            .with_text(
                "within_tolerance",
                self.rows
                    .iter()
                    .map(|r| match Self::within_tolerance(r) {
                        Some(true) => "yes".into(),
                        Some(false) => "no".into(),
                        None => String::new(),
                    })
                    .collect(),
            )
    }

    /// CSV of the sign-pattern study: one row per pattern and method.
    pub fn sign_patterns_csv(&self) -> CsvTable {
        let mut pattern = Vec::new();
        let mut method = Vec::new();
        let (mut mx, mut mn, mut sd) = (Vec::new(), Vec::new(), Vec::new());
        for (eps, stats) in &self.sign_patterns {
            for (m, s) in METHODS.iter().zip(stats) {
                pattern.push(eps.iter().map(|e| format!("{e:+}")).collect::<Vec<_>>().join(" "));
                method.push(m.name().to_string());
                mx.push(s.max_abs_deg);
                mn.push(s.mean_deg);
                sd.push(s.std_deg);
            }
        }
        CsvTable::new()
            .with_text("eps12_eps21_eps22_eps31_eps32_deg", pattern)
            .with_text("method", method)
            .with_f64("max_abs_err_deg", mx)
            .with_f64("mean_err_deg", mn)
            .with_f64("std_err_deg", sd)
    }

    /// The markdown report: our values beside the paper's, the tolerances, the sign spread.
    pub fn markdown(&self) -> String {
        let c = &self.config;
        let mut s = String::new();
        s.push_str("# Table 1 of Xian et al. (2014), reproduced\n\n");
        s.push_str(&format!(
            "d = {}, input angle 0:{}:180 deg ({} angles), biases {:+} mV on every unit, installation errors \
             (eps12, eps21, eps22, eps31, eps32) = ({}) deg, white noise {} mV; seed {}, {} draws for B+AE+N \
             (value = mean over draws, +- = standard deviation over draws). Error e = phi_est - phi_true \
             wrapped into [-90, 90) deg; std with n - 1. Paper values in parentheses.\n\n",
            c.d,
            c.step_deg,
            c.angles_deg().len(),
            c.bias_v * 1e3,
            c.eps_deg.iter().map(|e| format!("{e:+}")).collect::<Vec<_>>().join(", "),
            c.noise_v * 1e3,
            c.seed,
            c.draws
        ));
        s.push_str("| Method | Errors | max abs e (deg) | mean e (deg) | std e (deg) | within tolerance |\n");
        s.push_str("|---|---|---|---|---|---|\n");
        let fmt = |x: f64, sp: Option<f64>, p: Option<f64>| {
            let mut t = format!("{x:.3}");
            if let Some(sp) = sp {
                t.push_str(&format!(" +- {sp:.3}"));
            }
            if let Some(p) = p {
                t.push_str(&format!(" ({p:.2})"));
            }
            t
        };
        for r in &self.rows {
            let tol = match Self::within_tolerance(r) {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "-",
            };
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} |\n",
                r.method.label(),
                r.source.label(),
                fmt(r.stats.max_abs_deg, r.spread.map(|x| x.max_abs_deg), r.paper.map(|p| p.max_abs_deg)),
                fmt(r.stats.mean_deg, r.spread.map(|x| x.mean_deg), r.paper.map(|p| p.mean_deg)),
                fmt(r.stats.std_deg, r.spread.map(|x| x.std_deg), r.paper.map(|p| p.std_deg)),
                tol
            ));
        }
        s.push_str(&format!(
            "\nTolerances (issue 4, noise-free rows): std within {STD_TOLERANCE_DEG} deg of the paper; LS max |e| \
             within {LS_MAX_TOLERANCE_DEG} deg. The noisy row has no stated tolerance.\n\n"
        ));
        s.push_str("## Other sign patterns of the installation errors (B+AE, all 32)\n\n");
        s.push_str("| Method | max abs e range (deg) | mean e range (deg) | std e range (deg) |\n|---|---|---|---|\n");
        for sp in &self.sign_spread {
            s.push_str(&format!(
                "| {} | {:.3} .. {:.3} | {:.3} .. {:.3} | {:.3} .. {:.3} |\n",
                sp.method.label(),
                sp.min.max_abs_deg,
                sp.max.max_abs_deg,
                sp.min.mean_deg,
                sp.max.mean_deg,
                sp.min.std_deg,
                sp.max.std_deg
            ));
        }
        s
    }
}

#[cfg(test)]
#[path = "table1_tests.rs"]
mod tests;
