//! Robustness (issue 8): bounded property tests that every parser and numerical entry point either
//! returns a result that is finite or flagged, or a typed error naming what is wrong, and never
//! panics; plus the numerical edge cases of issue 8 item 5 end to end.
//!
//! The case counts are small so the file stays fast in CI (release). For a long run (not CI):
//! `PROPTEST_CASES=100000 cargo test --release --test robustness` (docs/FUZZING.md).

use proptest::prelude::*;
use proptest::test_runner::Config;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

use skypol_calib::synth::{ideal_data, table2_truth, turntable_rad};
use skypol_calib::{CalibConfig, CalibData, CalibError, calibrate, paper_nominal_rad};
use skypol_sim::Scenario;
use skypol_sim::calibfile::CalibFile;
use skypol_sim::motion::Trajectory;
use skypol_sim::samples::parse_samples;
use skypol_solver::{Method, PolOpUnit, SolveError, SolveFlags, model_voltages, paper_units, solve};

/// `cases` unless `PROPTEST_CASES` is set (then proptest's own reading of it wins).
fn cfg(cases: u32) -> Config {
    let mut c = Config::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    // CI runs the same cases every time (no flaky failures); set PROPTEST_RNG_SEED to explore.
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = proptest::test_runner::RngSeed::Fixed(0x736b_7970_6f6c);
    }
    c
}

// ---------------------------------------------------------------------------------------------
// Value strategies
// ---------------------------------------------------------------------------------------------

/// Floats a user or a broken device can produce: special values, extremes, plain numbers.
fn nasty_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(f64::MIN_POSITIVE),
        Just(1e-300),
        Just(-1e-300),
        Just(1e300),
        Just(-1e300),
        Just(1e9),
        -1e6f64..1e6,
        -1.0f64..1.0,
        any::<f64>(),
    ]
}

/// Finite voltages, from sub-microvolt to beyond any ADC range.
fn finite_voltage() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1.0f64..1.0,
        -20.0f64..20.0,
        Just(0.0),
        Just(1e-12),
        Just(-1e-12),
        Just(10.0),
        Just(-10.0),
        Just(154.0),
        Just(-154.0),
        Just(1e300),
        Just(-1e300),
        Just(f64::MAX),
        Just(f64::MIN),
    ]
}

/// Installation angles, radians: generic, exactly parallel and nearly parallel.
fn unit_angle() -> impl Strategy<Value = f64> {
    prop_oneof![-7.0f64..7.0, Just(0.0), Just(PI / 2.0), Just(PI / 3.0), Just(PI), Just(1e-9), Just(1e300),]
}

fn units_strategy() -> impl Strategy<Value = Vec<PolOpUnit>> {
    prop_oneof![
        // generic units
        prop::collection::vec((unit_angle(), unit_angle()), 0..6)
            .prop_map(|v| v.into_iter().map(|(a, b)| PolOpUnit { alpha1_rad: a, alpha2_rad: b }).collect()),
        // crossed units sharing (almost) one angle: parallel or nearly parallel sensitivity
        (2usize..5, -3.0f64..3.0, prop_oneof![Just(0.0), Just(1e-12), Just(1e-7), Just(1e-4)])
            .prop_map(|(n, a, spread)| (0..n).map(|i| PolOpUnit::crossed(a + spread * i as f64)).collect()),
        // a unit whose two polarizers are parallel (no signal) next to good ones
        (0.0f64..3.0).prop_map(|a| {
            let mut u = paper_units();
            u[1] = PolOpUnit { alpha1_rad: a, alpha2_rad: a };
            u
        }),
        Just(paper_units()),
    ]
}

// ---------------------------------------------------------------------------------------------
// Scenario parser and validator
// ---------------------------------------------------------------------------------------------

/// The bases the mutations start from: every scenario in skies/, and one that has every optional
/// section ([clouds], [calibration], a turntable motion, explicit bands).
fn scenario_bases() -> Vec<String> {
    let mut v: Vec<String> = [
        include_str!("../skies/default.toml"),
        include_str!("../skies/changsha-sunset-berry.toml"),
        include_str!("../skies/golden-spa-test.toml"),
        include_str!("../skies/singapore-tropical-noon.toml"),
        include_str!("../skies/tromso-winter-morning.toml"),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.push(FULL_SCENARIO.to_string());
    v
}

const FULL_SCENARIO: &str = r#"
title = "every section"
[site]
latitude_deg = 28.2
longitude_deg = 112.9
altitude_m = 50.0
pressure_hpa = 1007.3
temperature_c = 14.7
delta_t_s = 69.0
start_utc = "2014-06-21T02:00:00Z"
[sky]
model = "berry"
d_max = 0.75
rho = 0.0279
wavelengths_nm = [450.0, 550.0, 650.0]
weights_nm = [100.0, 100.0, 100.0]
[clouds]
base_height_m = 2000.0
cover_fraction = 0.4
optical_thickness_mean = 10.0
optical_thickness_log_sd = 0.7
horizontal_scale_m = 1000.0
wind_east_m_per_s = 5.0
wind_north_m_per_s = 0.0
seed = 1
[sensor]
preset = "polns-xian2014"
installation_errors_deg = [[0.0, 1.4], [1.4, 2.6], [2.1, 1.0]]
biases_mv = [-1.2, -8.9, -5.4]
quadrature_rays = 16
[motion]
kind = "turntable"
heading_deg = 10.0
step_deg = 9.2072
steps = 5
dwell_s = 1.0
tilt_noise_deg = 0.1
[sampling]
rate_hz = 10.0
duration_s = 2.0
seed = 3
[calibration]
source = "lcd"
method = "gn"
steps = 20
step_deg = 9.2072
dwell_s = 10.0
sample_rate_hz = 100.0
epochs_per_step = 10
lcd_dop = 0.9
"#;

/// Every (dotted path) leaf of a TOML table.
fn leaves(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(sub) => leaves(sub, &p, out),
            _ => out.push(p),
        }
    }
}

fn get_parent<'a>(t: &'a mut toml::Table, path: &str) -> Option<(&'a mut toml::Table, String)> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop()?.to_string();
    let mut cur = t;
    for p in parts {
        cur = cur.get_mut(p)?.as_table_mut()?;
    }
    Some((cur, last))
}

/// One mutation of a scenario: which leaf (index modulo the leaf count) and what to do with it.
#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    SetFloat(usize, f64),
    SetInt(usize, i64),
    SetString(usize, String),
    SetArray(usize, Vec<f64>),
    DeleteSection(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let idx = 0usize..1000;
    prop_oneof![
        idx.clone().prop_map(Mutation::Delete),
        (idx.clone(), nasty_f64()).prop_map(|(i, x)| Mutation::SetFloat(i, x)),
        (
            idx.clone(),
            prop_oneof![Just(0i64), Just(-1), Just(1), Just(i64::MAX), Just(i64::MIN), any::<i64>()]
        )
            .prop_map(|(i, x)| Mutation::SetInt(i, x)),
        (idx.clone(), prop_oneof![Just(String::new()), "[a-z_\\-0-9:.+]{0,24}".prop_map(|s| s)])
            .prop_map(|(i, s)| Mutation::SetString(i, s)),
        (idx.clone(), prop::collection::vec(nasty_f64(), 0..5)).prop_map(|(i, v)| Mutation::SetArray(i, v)),
        idx.prop_map(Mutation::DeleteSection),
    ]
}

fn apply(t: &mut toml::Table, m: &Mutation) {
    let mut ls = Vec::new();
    leaves(t, "", &mut ls);
    if ls.is_empty() {
        return;
    }
    let pick = |i: &usize| ls[*i % ls.len()].clone();
    let set = |t: &mut toml::Table, path: &str, v: toml::Value| {
        if let Some((parent, key)) = get_parent(t, path) {
            parent.insert(key, v);
        }
    };
    match m {
        Mutation::Delete(i) => {
            if let Some((parent, key)) = get_parent(t, &pick(i)) {
                parent.remove(&key);
            }
        }
        Mutation::SetFloat(i, x) => set(t, &pick(i), toml::Value::Float(*x)),
        Mutation::SetInt(i, x) => set(t, &pick(i), toml::Value::Integer(*x)),
        Mutation::SetString(i, s) => set(t, &pick(i), toml::Value::String(s.clone())),
        Mutation::SetArray(i, v) => {
            set(t, &pick(i), toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect()))
        }
        Mutation::DeleteSection(i) => {
            let sections: Vec<String> = t.keys().cloned().collect();
            let s = sections[*i % sections.len()].clone();
            t.remove(&s);
        }
    }
}

/// The contract of the scenario front end: parse and validate never panic; a failure is an
/// `InputError` naming the source and a non-empty key.
fn check_scenario_text(text: &str) -> Result<(), TestCaseError> {
    match Scenario::parse(text, "fuzz.toml") {
        Err(e) => {
            // Parse errors carry the position: `fuzz.toml:LINE:COLUMN`.
            prop_assert!(e.source.starts_with("fuzz.toml"), "{}", e.source);
            prop_assert!(!e.key.is_empty(), "parse error without a key: {e}\n--- input ---\n{text}");
        }
        Ok(s) => {
            if let Err(e) = s.validate("fuzz.toml") {
                prop_assert_eq!(&e.source, "fuzz.toml");
                prop_assert!(!e.key.is_empty(), "validation error without a key: {e}\n--- input ---\n{text}");
                prop_assert!(!e.allowed.is_empty(), "validation error without what is allowed: {e}");
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cfg(256))]

    /// Arbitrary text (mostly not TOML at all).
    #[test]
    fn scenario_parse_arbitrary_text(text in "(?s).{0,200}") {
        check_scenario_text(&text)?;
    }

    /// TOML-shaped noise: known and unknown section names, keys and values.
    #[test]
    fn scenario_parse_toml_shaped(
        lines in prop::collection::vec(
            prop_oneof![
                "\\[(site|sky|clouds|sensor|motion|sampling|calibration|sweep|sweep\\.grid|x)\\]",
                "[a-z_]{1,22} = (-?[0-9]{1,6}(\\.[0-9]{0,4})?|nan|inf|-inf|\"[a-z0-9:+\\-]{0,20}\"|\\[[0-9., ]{0,12}\\]|true)",
            ],
            0..12,
        )
    ) {
        check_scenario_text(&lines.join("\n"))?;
    }

    /// Random deletions and random values (NaN, inf, huge, negative, wrong types) in real
    /// scenarios, then the full validation.
    #[test]
    fn scenario_mutations_validate_or_name_the_key(
        base in 0usize..6,
        muts in prop::collection::vec(mutation(), 1..4),
    ) {
        let bases = scenario_bases();
        let mut t: toml::Table = toml::from_str(&bases[base]).unwrap();
        for m in &muts {
            apply(&mut t, m);
        }
        let text = toml::to_string(&t).unwrap();
        check_scenario_text(&text)?;
    }
}

/// Syntax errors away from any key (a control character in a comment, found by the `scenario`
/// fuzzer) still name a key.
#[test]
fn scenario_syntax_error_outside_a_key_names_a_key() {
    for text in ["# comment \u{0}\n", "[site]\n# x\u{7}\n", "\u{1}", "[site]\nlatitude_deg = 1 # \u{0}\n"] {
        let e = Scenario::parse(text, "x.toml").unwrap_err();
        assert!(!e.key.is_empty(), "{text:?}: {e}");
    }
}

/// Rows at -1e308 and 1e308 s (a span that overflows f64) are refused, not interpolated into NaN.
#[test]
fn trajectory_with_overflowing_time_span_is_refused() {
    let e = Trajectory::parse("t_s,heading_deg,pitch_deg,roll_deg\n-1e308,0,0,0\n1e308,0,0,0\n", "t.csv")
        .unwrap_err();
    assert!(e.key.contains("t_s"), "{e}");
}

/// The unmutated bases are valid (so the mutation test starts from good files).
#[test]
fn scenario_bases_are_valid() {
    for b in scenario_bases() {
        let s = Scenario::parse(&b, "base.toml").unwrap();
        s.validate("base.toml").unwrap_or_else(|e| panic!("{e}"));
    }
}

// ---------------------------------------------------------------------------------------------
// Samples CSV reader
// ---------------------------------------------------------------------------------------------

fn check_samples_bytes(bytes: &[u8]) -> Result<(), TestCaseError> {
    match parse_samples("fuzz.csv", bytes) {
        Err(e) => {
            prop_assert_eq!(&e.source, "fuzz.csv");
            prop_assert!(!e.key.is_empty(), "{e}");
        }
        Ok(s) => {
            prop_assert!(s.n_units() >= 2);
            prop_assert_eq!(s.all_voltages_v().len(), s.len() * s.n_units());
            prop_assert!(s.all_voltages_v().iter().all(|v| v.is_finite()), "non-finite voltage accepted");
            for c in [s.t_s(), s.phi_true_deg(), s.d_true()].into_iter().flatten() {
                prop_assert_eq!(c.len(), s.len());
                prop_assert!(c.iter().all(|v| v.is_finite()));
            }
            for k in 0..s.len() {
                prop_assert_eq!(s.voltages_v(k).len(), s.n_units());
            }
            for h in s.header().to_vec() {
                if let Some(Ok(col)) = s.column(&h) {
                    prop_assert_eq!(col.len(), s.len(), "column {}", h);
                }
            }
            // Every sample goes through every solver without a panic.
            let units = skypol_solver::evenly_spaced_units(s.n_units());
            for k in 0..s.len().min(8) {
                for m in Method::ALL {
                    check_solution(m, s.voltages_v(k), &units)?;
                }
            }
        }
    }
    Ok(())
}

/// One valid samples file, as the simulator writes it.
fn valid_csv(rows: &[(f64, f64, f64, f64)]) -> String {
    let mut s = String::from("# comment\nt_s,v1_v,v2_v,v3_v,phi_true_deg,d_true,rotation_deg\n");
    for (k, (a, b, c, r)) in rows.iter().enumerate() {
        s.push_str(&format!("{},{a:?},{b:?},{c:?},30.0,0.5,{r:?}\n", k as f64 * 0.01));
    }
    s
}

#[derive(Clone, Debug)]
enum ByteEdit {
    Insert(usize, u8),
    Delete(usize),
    Replace(usize, u8),
    Splice(usize, &'static str),
}

fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    let special = prop_oneof![
        Just(","),
        Just("\n"),
        Just("\""),
        Just("NaN"),
        Just("inf"),
        Just("-inf"),
        Just("1e400"),
        Just("v1_v"),
        Just("v4_v"),
        Just("v0_v"),
        Just("#"),
        Just("\r\n"),
        Just(""),
        Just("\u{feff}"),
        Just("\u{0}"),
    ];
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| ByteEdit::Insert(i, b)),
        any::<usize>().prop_map(ByteEdit::Delete),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| ByteEdit::Replace(i, b)),
        (any::<usize>(), special).prop_map(|(i, s)| ByteEdit::Splice(i, s)),
    ]
}

fn edit(bytes: &mut Vec<u8>, e: &ByteEdit) {
    let n = bytes.len().max(1);
    match e {
        ByteEdit::Insert(i, b) => bytes.insert(i % (bytes.len() + 1), *b),
        ByteEdit::Delete(i) if !bytes.is_empty() => {
            bytes.remove(i % n);
        }
        ByteEdit::Replace(i, b) if !bytes.is_empty() => bytes[i % n] = *b,
        ByteEdit::Splice(i, s) => {
            let at = i % (bytes.len() + 1);
            bytes.splice(at..at, s.bytes());
        }
        _ => {}
    }
}

proptest! {
    #![proptest_config(cfg(512))]

    #[test]
    fn samples_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        check_samples_bytes(&bytes)?;
    }

    #[test]
    fn samples_csv_shaped(
        header in prop::collection::vec(
            prop_oneof![Just("v1_v"), Just("v2_v"), Just("v3_v"), Just("v10_v"), Just("t_s"),
                        Just("d_true"), Just("phi_true_deg"), Just("x"), Just("")], 0..6),
        rows in prop::collection::vec(prop::collection::vec(
            prop_oneof![nasty_f64().prop_map(|x| format!("{x:?}")), Just(String::new()),
                        Just("abc".to_string()), Just(" 1.5 ".to_string())], 0..7), 0..6),
    ) {
        let mut s = header.join(",");
        s.push('\n');
        for r in rows {
            s.push_str(&r.join(","));
            s.push('\n');
        }
        check_samples_bytes(s.as_bytes())?;
    }

    #[test]
    fn samples_mutated_valid_file(
        rows in prop::collection::vec((finite_voltage(), finite_voltage(), finite_voltage(), -400.0f64..400.0), 1..6),
        edits in prop::collection::vec(byte_edit(), 1..5),
    ) {
        let mut bytes = valid_csv(&rows).into_bytes();
        check_samples_bytes(&bytes)?;
        for e in &edits {
            edit(&mut bytes, e);
        }
        check_samples_bytes(&bytes)?;
    }
}

// ---------------------------------------------------------------------------------------------
// calib.json loader
// ---------------------------------------------------------------------------------------------

const CALIB_JSON: &str = r#"{
  "format_version": 1,
  "installation_angles_deg": [[0.0, 88.6], [58.6, 147.4], [117.9, 209.0]],
  "biases_v": [-0.0012, -0.0089, -0.0054],
  "method": "lssvm",
  "nominal_angles_deg": [[0.0, 90.0], [60.0, 150.0], [120.0, 210.0]],
  "phi0_deg": 0.0,
  "error_curve": {"x_rad": [0.1, 0.5, 1.2], "beta": [0.01, -0.02, 0.005], "offset_rad": 0.001,
                  "sigma": 0.5, "phi0_rad": 0.0}
}"#;

/// A loaded calibration must give finite units, and applying it must never turn a finite angle
/// or finite voltages into NaN silently.
fn check_calib_text(text: &str) -> Result<(), TestCaseError> {
    match CalibFile::parse(text, "fuzz.json") {
        Err(e) => {
            prop_assert_eq!(&e.source, "fuzz.json");
            prop_assert!(!e.key.is_empty(), "{e}");
        }
        Ok(f) => {
            prop_assert!(f.n_units() >= 2);
            let units = f.solver_units();
            prop_assert_eq!(units.len(), f.n_units());
            prop_assert!(units.iter().all(|u| u.alpha1_rad.is_finite() && u.alpha2_rad.is_finite()));
            let mut v = vec![0.01; f.n_units()];
            f.correct_voltages(&mut v);
            prop_assert!(v.iter().all(|x| x.is_finite()), "bias correction gave {:?}", v);
            for phi in [0.0, 0.3, 1.5, 3.0] {
                let c = f.correct_phi_rad(phi);
                prop_assert!(c.is_finite(), "correct_phi_rad({phi}) = {c} for a file that loaded:\n{text}");
            }
            for m in Method::ALL {
                let _ = solve(m, &v, &units);
            }
            // Round trip.
            let g = CalibFile::parse(&f.to_json(), "rt.json");
            prop_assert!(g.is_ok(), "a loaded file does not reload after saving: {:?}", g.err());
        }
    }
    Ok(())
}

fn json_leaves(v: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                out.push(format!("{prefix}/{k}"));
                json_leaves(x, &format!("{prefix}/{k}"), out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                out.push(format!("{prefix}/{i}"));
                json_leaves(x, &format!("{prefix}/{i}"), out);
            }
        }
        _ => {}
    }
}

fn json_value() -> impl Strategy<Value = serde_json::Value> {
    prop_oneof![
        Just(serde_json::Value::Null),
        any::<bool>().prop_map(serde_json::Value::Bool),
        nasty_f64()
            .prop_map(|x| serde_json::Number::from_f64(x)
                .map_or(serde_json::Value::Null, serde_json::Value::Number)),
        any::<i64>().prop_map(|x| serde_json::json!(x)),
        Just(serde_json::json!(1e-300)),
        Just(serde_json::json!(1e300)),
        Just(serde_json::json!(1e-160)),
        Just(serde_json::json!([])),
        Just(serde_json::json!([1.0, 2.0])),
        Just(serde_json::json!([[0.0, 90.0], [60.0, 150.0]])),
        "[a-z]{0,6}".prop_map(serde_json::Value::String),
    ]
}

proptest! {
    #![proptest_config(cfg(512))]

    #[test]
    fn calib_json_arbitrary_text(text in "(?s).{0,200}") {
        check_calib_text(&text)?;
    }

    #[test]
    fn calib_json_mutations(
        muts in prop::collection::vec((any::<usize>(), prop::option::of(json_value())), 1..4),
    ) {
        let mut v: serde_json::Value = serde_json::from_str(CALIB_JSON).unwrap();
        for (i, new) in &muts {
            let mut ls = Vec::new();
            json_leaves(&v, "", &mut ls);
            if ls.is_empty() {
                break;
            }
            let path = ls[i % ls.len()].clone();
            let (parent, key) = path.rsplit_once('/').unwrap();
            let Some(p) = v.pointer_mut(parent) else { continue };
            match (p, new) {
                (serde_json::Value::Object(m), None) => {
                    m.remove(key);
                }
                (serde_json::Value::Object(m), Some(x)) => {
                    m.insert(key.to_string(), x.clone());
                }
                (serde_json::Value::Array(a), None) => {
                    let k: usize = key.parse().unwrap();
                    a.remove(k);
                }
                (serde_json::Value::Array(a), Some(x)) => {
                    let k: usize = key.parse().unwrap();
                    a[k] = x.clone();
                }
                _ => {}
            }
        }
        check_calib_text(&serde_json::to_string(&v).unwrap())?;
    }
}

#[test]
fn calib_json_base_loads() {
    let f = CalibFile::parse(CALIB_JSON, "c.json").unwrap();
    assert!(f.correct_phi_rad(0.3).is_finite());
}

// ---------------------------------------------------------------------------------------------
// Trajectory CSV
// ---------------------------------------------------------------------------------------------

fn check_trajectory(text: &str) -> Result<(), TestCaseError> {
    match Trajectory::parse(text, "fuzz.csv") {
        Err(e) => {
            prop_assert_eq!(&e.source, "fuzz.csv");
            prop_assert!(!e.key.is_empty(), "{e}");
        }
        Ok(tr) => {
            prop_assert!(!tr.is_empty());
            for t in [-1e9, -1.0, 0.0, 0.5, 1.0, 3.7, 10.0, 1e6, 1e300] {
                let h = tr.hpr_at(t);
                prop_assert!(h.iter().all(|x| x.is_finite()), "hpr_at({t}) = {h:?} for\n{text}");
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cfg(512))]

    #[test]
    fn trajectory_arbitrary_text(text in "(?s).{0,200}") {
        check_trajectory(&text)?;
    }

    #[test]
    fn trajectory_generated(
        quat in any::<bool>(),
        rows in prop::collection::vec((nasty_f64(), nasty_f64(), nasty_f64(), nasty_f64(), nasty_f64()), 0..6),
        monotone in any::<bool>(),
    ) {
        let mut s = if quat { "t_s,qw,qx,qy,qz\n".to_string() } else { "t_s,heading_deg,pitch_deg,roll_deg\n".to_string() };
        for (k, (t, a, b, c, d)) in rows.iter().enumerate() {
            let t = if monotone { k as f64 + 0.0 * t } else { *t };
            if quat {
                // near-unit quaternions from the draws (normalised when finite)
                let n = (a * a + b * b + c * c + d * d).sqrt();
                let (w, x, y, z) = if n.is_finite() && n > 0.0 { (a / n, b / n, c / n, d / n) } else { (*a, *b, *c, *d) };
                s.push_str(&format!("{t:?},{w:?},{x:?},{y:?},{z:?}\n"));
            } else {
                s.push_str(&format!("{t:?},{a:?},{b:?},{c:?}\n"));
            }
        }
        check_trajectory(&s)?;
    }
}

// ---------------------------------------------------------------------------------------------
// Solvers
// ---------------------------------------------------------------------------------------------

/// The solver contract: never panic; `Ok` has finite figures unless flagged; a good solution has
/// phi in [0, pi), d in [0, 1] (else it would be flagged), finite residual and condition.
fn check_solution(m: Method, v: &[f64], units: &[PolOpUnit]) -> Result<(), TestCaseError> {
    match solve(m, v, units) {
        Err(e) => {
            let _ = e.to_string();
            if v.iter().any(|x| !x.is_finite()) && v.len() == units.len() && units.len() >= 2 {
                // NaN/inf input must never be solved into an angle.
                prop_assert!(
                    matches!(
                        e,
                        SolveError::NonFiniteVoltage { .. }
                            | SolveError::NonFiniteAngle { .. }
                            | SolveError::DegenerateGeometry(_)
                    ),
                    "{m}: {e:?}"
                );
            }
        }
        Ok(s) => {
            prop_assert!(v.iter().all(|x| x.is_finite()), "{m}: a non-finite voltage was solved: {s:?}");
            if s.flags.contains(SolveFlags::SINGULAR) || s.flags.contains(SolveFlags::NONFINITE_INPUT) {
                prop_assert!(s.phi_rad.is_nan() && s.d.is_nan(), "{m}: singular but numbers: {s:?}");
            } else {
                prop_assert!(
                    s.phi_rad.is_finite() && (0.0..PI).contains(&s.phi_rad),
                    "{m}: phi {s:?} v {v:?} units {units:?}"
                );
                prop_assert!(s.d.is_finite() && s.d >= 0.0, "{m}: d {s:?} v {v:?} units {units:?}");
                prop_assert!(
                    !s.condition.is_nan(),
                    "{m}: NaN condition unflagged? {s:?} v {v:?} units {units:?}"
                );
            }
            if s.flags.is_good() {
                prop_assert!(s.d >= skypol_solver::MIN_DEGREE && s.d <= 1.0, "{m}: {s:?}");
                prop_assert!(
                    s.condition.is_finite() && s.condition <= skypol_solver::COND_LIMIT,
                    "{m}: {s:?}"
                );
                // A good solution always has a finite residual (an overflowing one is flagged
                // `residual_overflow`; fuzzing finding 1 in docs/FUZZING.md, fixed).
                prop_assert!(
                    s.residual.is_finite(),
                    "{m}: good solution with residual {}: v {v:?} units {units:?}",
                    s.residual
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cfg(1024))]

    #[test]
    fn solvers_on_arbitrary_voltages(
        units in units_strategy(),
        v in prop::collection::vec(prop_oneof![8 => finite_voltage(), 1 => nasty_f64()], 0..6),
    ) {
        for m in Method::ALL {
            check_solution(m, &v, &units)?;
        }
    }

    /// Equal voltages on every unit, any magnitude (unpolarized light plus a common offset).
    #[test]
    fn solvers_on_equal_voltages(n in 2usize..6, x in finite_voltage()) {
        let units = skypol_solver::evenly_spaced_units(n);
        for m in Method::ALL {
            check_solution(m, &vec![x; n], &units)?;
        }
    }

    /// Model voltages at any angle and degree (incl. d = 0 and d -> 1) with small noise.
    #[test]
    fn solvers_on_model_voltages(
        units in units_strategy(),
        phi in -10.0f64..10.0,
        d in prop_oneof![Just(0.0), Just(1e-9), 0.0f64..1.0, Just(0.999999), Just(1.0)],
        noise in prop::collection::vec(-1e-3f64..1e-3, 6),
    ) {
        let mut v = model_voltages(phi, d, &units);
        for (x, e) in v.iter_mut().zip(&noise) {
            *x += e;
        }
        for m in Method::ALL {
            check_solution(m, &v, &units)?;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Calibration
// ---------------------------------------------------------------------------------------------

fn check_calibration(data: &CalibData, nominal: &[[f64; 2]], cfg: &CalibConfig) -> Result<(), TestCaseError> {
    match calibrate(data, nominal, cfg) {
        Err(e) => {
            let _ = e.to_string();
            let _ = e.is_divergence();
        }
        Ok(c) => {
            let p = c.params.to_vec();
            prop_assert!(p.iter().all(|x| x.is_finite()), "Ok with non-finite parameters {p:?}");
            prop_assert!(!c.history.is_empty());
            let se = c.last().standard_errors().to_vec();
            prop_assert!(se.iter().all(|x| !x.is_nan()), "NaN standard errors {se:?}");
            prop_assert!(c.last().indicator.is_finite());
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cfg(192))]

    /// Arbitrary voltages and rotations (incl. NaN, inf, huge and all-equal).
    #[test]
    fn calibrate_arbitrary_data(
        n_units in 2usize..4,
        n in 0usize..24,
        vs in prop::collection::vec(prop_oneof![6 => -1.0f64..1.0, 1 => finite_voltage(), 1 => nasty_f64()], 96),
        rots in prop::collection::vec(prop_oneof![6 => -4.0f64..4.0, 1 => nasty_f64(), 1 => Just(0.0)], 24),
        lm in any::<bool>(),
    ) {
        let data = CalibData {
            n_units,
            rotations_rad: rots[..n].to_vec(),
            voltages_v: vs[..n * n_units].to_vec(),
        };
        let nominal: Vec<[f64; 2]> = (0..n_units).map(|i| {
            let a = i as f64 * PI / n_units as f64;
            [a, a + PI / 2.0]
        }).collect();
        let cfg = CalibConfig {
            method: if lm { skypol_calib::Method::LevenbergMarquardt } else { skypol_calib::Method::GaussNewton },
            ..CalibConfig::default()
        };
        check_calibration(&data, &nominal, &cfg)?;
    }

    /// Plausible turntable data with large perturbations: wrong nominal angles, big biases,
    /// saturated or dead channels.
    #[test]
    fn calibrate_perturbed_turntable_data(
        steps in 9usize..25,
        step_deg in prop_oneof![Just(9.2072), 0.001f64..179.0, Just(180.0), Just(90.0)],
        d in prop_oneof![Just(0.0), 0.0f64..1.0, Just(0.999)],
        bias in prop::collection::vec(-0.5f64..0.5, 3),
        dead in prop::option::of((0usize..3, finite_voltage())),
        lm in any::<bool>(),
    ) {
        let nominal = paper_nominal_rad();
        let mut truth = table2_truth();
        truth.biases_v = bias;
        let mut n = || 0.0;
        let mut data = ideal_data(&nominal, &truth, d, &turntable_rad(steps, step_deg.to_radians()), 1, 0.0, &mut n);
        if let Some((unit, v)) = dead {
            for k in 0..data.len() {
                data.voltages_v[k * 3 + unit] = v;
            }
        }
        if data.voltages_v.iter().any(|v| !v.is_finite()) {
            return Ok(()); // d = 1 exactly is outside the model
        }
        let cfg = CalibConfig {
            method: if lm { skypol_calib::Method::LevenbergMarquardt } else { skypol_calib::Method::GaussNewton },
            ..CalibConfig::default()
        };
        check_calibration(&data, &nominal, &cfg)?;
    }
}

// ---------------------------------------------------------------------------------------------
// Numerical edge cases (issue 8 item 5)
// ---------------------------------------------------------------------------------------------

/// d -> 0: the angle is undefined; every method flags it, d is reported (near 0), and the
/// navigation row carries the flag into navigation.csv.
#[test]
fn degree_to_zero_is_flagged_and_d_reported() {
    let units = paper_units();
    for d in [0.0, 1e-6, 1e-3] {
        let v = model_voltages(0.7, d, &units);
        for m in Method::ALL {
            let s = solve(m, &v, &units).unwrap();
            assert!(s.flags.contains(SolveFlags::LOW_DEGREE), "{m} d={d}: {s:?}");
            assert!(s.d.is_finite() && s.d < skypol_solver::MIN_DEGREE, "{m}: d reported {s:?}");
        }
    }
    let obs = skypol_sim::navigate::Observation {
        t_s: 0.0,
        voltages_v: model_voltages(0.7, 0.0, &units),
        sun_world: skypol_polar::DVec3::new(0.0, 0.6, 0.8),
        pitch_imu_rad: 0.0,
        roll_imu_rad: 0.0,
        heading_true_rad: Some(0.0),
        phi_true_rad: Some(0.7),
    };
    let cfg = skypol_sim::navigate::NavConfig {
        units: units.clone(),
        biases_v: vec![0.0; 3],
        methods: Method::ALL.to_vec(),
        initial_prior_rad: Some(0.0),
    };
    for rows in skypol_sim::navigate::navigate(&[obs], &cfg) {
        let r = &rows[0];
        assert!(r.solve_flags.contains(SolveFlags::LOW_DEGREE), "{r:?}");
        assert!(r.d.is_finite() && r.d < 0.01, "{r:?}");
        let csv =
            skypol_sim::report::navigation_csv(&[Method::LeastSquares], std::slice::from_ref(&rows)).unwrap();
        assert!(String::from_utf8(csv).unwrap().contains("low_degree"));
    }
}

/// Finite but huge voltages are not reported as a non-finite input (their sum overflowed).
#[test]
fn huge_finite_voltages_are_not_flagged_nonfinite() {
    let s = skypol_solver::solve_ls(&[f64::MAX; 3], &paper_units()).unwrap();
    assert!(!s.flags.contains(SolveFlags::NONFINITE_INPUT), "{s:?}");
    assert!(!s.flags.is_good(), "{s:?}");
}

/// LOG104 under-range: inputs below 100 pA (and zero) are flagged and the output stays finite.
#[test]
fn log104_under_range_is_flagged_and_finite() {
    use skypol_sensor::Log104;
    for l in [Log104::ideal(), Log104::datasheet_typical()] {
        for (i1, i2) in [(50e-12, 1e-6), (1e-6, 0.0), (0.0, 0.0), (-1e-9, 1e-9), (99e-12, 99e-12)] {
            let (v, st) = l.output_v(i1, i2);
            assert!(st.under_range, "{i1} {i2}");
            assert!(v.is_finite(), "{i1} {i2}: {v}");
        }
        let (v, st) = l.output_v(1e-6, 2e-6);
        assert!(!st.under_range && !st.over_range && v.is_finite());
        let (v, st) = l.output_v(5e-3, 1e-6);
        assert!(st.over_range && v.is_finite());
    }
}

/// ADC saturation: inputs beyond the range clip to the end codes, flagged; the clipped voltage is
/// the range end, never NaN or inf.
#[test]
fn adc_saturation_is_flagged_and_clipped() {
    use skypol_sensor::AdcRange;
    use skypol_sensor::ad7734::{Ad7734, CODE_MAX};
    for range in [AdcRange::Bipolar10, AdcRange::Unipolar5] {
        for quantize in [true, false] {
            let adc = Ad7734 { range, quantize, ..Ad7734::preset() };
            let fs = range.full_scale_v();
            let hi = adc.convert(fs * 1.5, 0.0);
            assert!(hi.overrange && hi.code == CODE_MAX && hi.volts.is_finite() && hi.volts <= fs, "{hi:?}");
            let lo = adc.convert(-fs * 1.5, 0.0);
            assert!(lo.overrange && lo.code == 0 && lo.volts.is_finite(), "{lo:?}");
            for x in [f64::INFINITY, f64::NEG_INFINITY, 1e300] {
                let c = adc.convert(x, 0.0);
                assert!(c.overrange && c.volts.is_finite(), "{x}: {c:?}");
            }
            let ok = adc.convert(0.5 * fs, 0.0);
            assert!(!ok.overrange);
        }
    }
}

/// Ill-conditioned unit geometry: exactly parallel units are an error naming the geometry;
/// nearly parallel ones are solved but flagged ill-conditioned by every method that uses them.
#[test]
fn ill_conditioned_geometry_is_flagged_or_refused() {
    let parallel = vec![PolOpUnit::crossed(0.3), PolOpUnit::crossed(0.3), PolOpUnit::crossed(0.3 + PI)];
    let v = [0.1, 0.1, 0.1];
    for m in Method::ALL {
        let e = solve(m, &v, &parallel).unwrap_err();
        assert!(matches!(e, SolveError::DegenerateGeometry(_)), "{m}: {e:?}");
        assert!(e.to_string().contains("parallel"), "{e}");
    }
    let no_signal = vec![PolOpUnit::from_deg(0.0, 0.0), PolOpUnit::from_deg(60.0, 60.0)];
    for m in Method::ALL {
        assert!(matches!(solve(m, &[0.0, 0.0], &no_signal), Err(SolveError::DegenerateGeometry(_))), "{m}");
    }
    // Spread 1e-7 rad: condition number ~1e7, above COND_LIMIT = 1e6.
    let nearly =
        vec![PolOpUnit::crossed(0.3), PolOpUnit::crossed(0.3 + 1e-7), PolOpUnit::crossed(0.3 + 2e-7)];
    let v = model_voltages(1.0, 0.5, &nearly);
    for m in Method::ALL {
        match solve(m, &v, &nearly) {
            Ok(s) => assert!(
                s.flags.contains(SolveFlags::ILL_CONDITIONED) || s.flags.contains(SolveFlags::SINGULAR),
                "{m}: {s:?}"
            ),
            Err(e) => assert!(matches!(e, SolveError::DegenerateGeometry(_)), "{m}: {e:?}"),
        }
    }
}

/// Calibration data that does not constrain the parameters: all measurements at one rotation
/// angle (or at angles equal modulo 180 deg, or fewer distinct angles than parameters) is an
/// error, not a number; so is unpolarized light (every voltage equal).
#[test]
fn unconstrained_calibration_is_an_error() {
    let nominal = paper_nominal_rad();
    let truth = table2_truth();
    let mut n = || 0.0;
    for positions in [vec![0.4], vec![0.4, 0.4 + PI, 0.4 - 2.0 * PI], turntable_rad(5, 0.3)] {
        let data = ideal_data(&nominal, &truth, 0.7, &positions, 12, 0.0, &mut n);
        for method in [skypol_calib::Method::GaussNewton, skypol_calib::Method::LevenbergMarquardt] {
            let cfg = CalibConfig { method, ..CalibConfig::default() };
            let e = calibrate(&data, &nominal, &cfg).unwrap_err();
            assert!(matches!(e, CalibError::TooFewDistinctAngles { .. }), "{positions:?}: {e}");
            assert!(!e.is_divergence());
        }
    }
    let flat = CalibData { n_units: 3, rotations_rad: turntable_rad(20, 0.16), voltages_v: vec![0.02; 60] };
    for method in [skypol_calib::Method::GaussNewton, skypol_calib::Method::LevenbergMarquardt] {
        let cfg = CalibConfig { method, ..CalibConfig::default() };
        assert!(calibrate(&flat, &nominal, &cfg).is_err(), "{method:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// End to end through the binary
// ---------------------------------------------------------------------------------------------

fn skypol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skypol"))
}

/// A run at local midnight (Changsha, UTC+8: 16:00 UTC): every sample is flagged sun_down and
/// log104_under_range/no_light in samples.csv, every navigation row says the sun is below the
/// horizon and has no heading, and nothing is NaN.
#[test]
fn night_run_is_flagged_everywhere() {
    let tmp = tempfile::tempdir().unwrap();
    let scn = tmp.path().join("night.toml");
    std::fs::write(
        &scn,
        "[site]\nlatitude_deg = 28.2\nlongitude_deg = 112.9\nstart_utc = \"2014-06-21T16:00:00Z\"\n\
         [sampling]\nrate_hz = 10.0\nduration_s = 1.0\nseed = 5\n",
    )
    .unwrap();
    let out = tmp.path().join("run");
    let o = skypol().arg("run").arg(&scn).args(["--quiet", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let samples = std::fs::read_to_string(out.join("samples.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(samples.as_bytes());
    let h = rdr.headers().unwrap().clone();
    let fl = h.iter().position(|c| c == "flags").unwrap();
    let mut n = 0;
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let f: u32 = rec[fl].parse().unwrap();
        assert!(f & skypol_sim::simulate::FLAG_SUN_DOWN != 0, "flags {f}");
        assert!(f & skypol_sensor::Flags::LOG104_UNDER_RANGE.0 != 0, "flags {f}");
        assert!(rec.iter().all(|c| !c.eq_ignore_ascii_case("nan")), "{rec:?}");
        n += 1;
    }
    assert_eq!(n, 10);
    let nav = std::fs::read_to_string(out.join("navigation.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(nav.as_bytes());
    let h = rdr.headers().unwrap().clone();
    let (hd, note) =
        (h.iter().position(|c| c == "heading_deg").unwrap(), h.iter().position(|c| c == "note").unwrap());
    let mut rows = 0;
    for rec in rdr.records() {
        let rec = rec.unwrap();
        assert!(rec[hd].is_empty(), "a heading at night: {rec:?}");
        assert!(!rec[note].is_empty(), "no note at night: {rec:?}");
        assert!(rec.iter().all(|c| !c.eq_ignore_ascii_case("nan")), "{rec:?}");
        rows += 1;
    }
    assert_eq!(rows, 40, "10 samples x 4 methods");
}

/// `skypol calibrate` on data taken at a single turntable angle: exit code 2 (bad input, not a
/// divergence), a message that says why, and no calib.json.
#[test]
fn calibrate_cli_single_angle_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let nominal = paper_nominal_rad();
    let mut n = || 0.0;
    let data = ideal_data(&nominal, &table2_truth(), 0.7, &[0.5], 30, 0.0, &mut n);
    let mut s = String::from("v1_v,v2_v,v3_v,rot_deg\n");
    for k in 0..data.len() {
        let r = data.row(k);
        s.push_str(&format!("{:?},{:?},{:?},{:?}\n", r[0], r[1], r[2], 28.6));
    }
    let csv = tmp.path().join("one.csv");
    std::fs::write(&csv, s).unwrap();
    let out = tmp.path().join("calib.json");
    let o = skypol()
        .arg("calibrate")
        .arg(&csv)
        .args(["--rotation-column", "rot_deg", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("distinct"), "{err}");
    assert!(!Path::new(&out).exists());
}
