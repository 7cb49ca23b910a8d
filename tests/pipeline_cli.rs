//! End-to-end tests of the tool chain a user of real hardware follows: `skypol simulate` a
//! turntable data set -> `skypol calibrate` it -> `skypol solve` with and without the calibration.
//! The sensor carries the installation errors and biases of the paper's Table 3.

use std::path::Path;
use std::process::Command;

fn skypol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skypol"))
}

/// A turntable under the morning sky (07:30 local time at Changsha: the zenith DoP is about 0.5,
/// enough to calibrate on the sky), 20 positions of 9.2072 deg (paper sec. 5.1), 10 samples each.
const TURNTABLE: &str = r#"
title = "turntable under the morning sky"
[site]
latitude_deg = 28.2
longitude_deg = 112.9
start_utc = "2014-06-20T23:30:00Z"
[sensor]
preset = "polns-xian2014"
installation_errors_deg = [[0.0, 1.4], [1.4, 2.6], [2.1, 1.0]]
biases_mv = [-1.2, -8.9, -5.4]
[motion]
kind = "turntable"
step_deg = 9.2072
steps = 20
dwell_s = 1.0
[sampling]
rate_hz = 10.0
duration_s = 20.0
seed = 3
"#;

fn ok(cmd: &mut Command) {
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{:?}: {}", o.status, String::from_utf8_lossy(&o.stderr));
}

fn phi_err_std(summary: &Path) -> f64 {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(summary).unwrap()).unwrap();
    v["phi_err_deg"]["std"].as_f64().unwrap()
}

/// Calibration on the simulated turntable data removes most of the angle error: the spread of the
/// LS angle error falls by more than a factor of 5 (the Table 3 errors are up to 2.6 deg), and the
/// estimated installation errors are within 4 standard errors of the true ones.
#[test]
fn simulate_calibrate_solve_chain() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("tt.toml"), TURNTABLE).unwrap();
    ok(skypol().arg("simulate").arg(d.join("tt.toml")).arg("--quiet").arg("--out").arg(d.join("sim")));
    let samples = d.join("sim/samples.csv");
    ok(skypol()
        .arg("calibrate")
        .arg(&samples)
        .args(["--rotation-column", "rotation_deg", "--quiet", "--out"])
        .arg(d.join("calib.json")));
    ok(skypol()
        .arg("solve")
        .arg(&samples)
        .arg("--quiet")
        .arg("--out")
        .arg(d.join("a.csv"))
        .arg("--summary")
        .arg(d.join("s0.json")));
    ok(skypol()
        .arg("solve")
        .arg(&samples)
        .arg("--quiet")
        .arg("--calib")
        .arg(d.join("calib.json"))
        .arg("--out")
        .arg(d.join("b.csv"))
        .arg("--summary")
        .arg(d.join("s1.json")));
    let (before, after) = (phi_err_std(&d.join("s0.json")), phi_err_std(&d.join("s1.json")));
    assert!(after < before / 5.0, "std before {before}, after {after}");

    let cal: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("calib.json")).unwrap()).unwrap();
    let est = cal["installation_errors_deg"].as_array().unwrap();
    let se = cal["installation_errors_se_deg"].as_array().unwrap();
    let truth = [[0.0, 1.4], [1.4, 2.6], [2.1, 1.0]];
    for i in 0..3 {
        for j in 0..2 {
            if (i, j) == (0, 0) {
                continue; // eps_11 = 0 by definition (paper eq. 17)
            }
            let (e, s) = (est[i][j].as_f64().unwrap(), se[i][j].as_f64().unwrap());
            assert!(
                (e - truth[i][j]).abs() < 4.0 * s + 0.05,
                "eps_{}{} = {e} +- {s}, true {}",
                i + 1,
                j + 1,
                truth[i][j]
            );
        }
    }
}

/// A calibration stopped by the iteration limit exits with code 3 and writes no file; a missing
/// rotation column exits with code 2 naming it.
#[test]
fn calibrate_exit_codes() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("tt.toml"), TURNTABLE).unwrap();
    ok(skypol().arg("simulate").arg(d.join("tt.toml")).arg("--quiet").arg("--out").arg(d.join("sim")));
    let samples = d.join("sim/samples.csv");
    let o = skypol()
        .arg("calibrate")
        .arg(&samples)
        .args(["--rotation-column", "rotation_deg", "--max-iter", "1", "--quiet", "--out"])
        .arg(d.join("c.json"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!d.join("c.json").exists());
    let o = skypol()
        .arg("calibrate")
        .arg(&samples)
        .args(["--rotation-column", "turntable_deg", "--quiet", "--out"])
        .arg(d.join("c.json"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("turntable_deg"));
    assert!(!d.join("c.json").exists());
}

/// `skypol simulate` refuses a bad scenario with exit code 2 and writes nothing.
#[test]
fn simulate_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("bad.toml"), "[sensor]\nfov_half_angle_deg = -3.0\n").unwrap();
    let o = skypol().arg("simulate").arg(d.join("bad.toml")).arg("--out").arg(d.join("o")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sensor.fov_half_angle_deg"));
    assert!(!d.join("o").exists());
}
