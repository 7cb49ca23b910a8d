//! Tests of the simulator: determinism across thread counts, truth consistent with the solver,
//! turntable and yaw-rate conventions, and the written dataset.

use chrono::{DateTime, Utc};
use skypol_polar::SpectralBands;
use skypol_sensor::{Sensor, SensorParams, presets};
use skypol_sky::{RayleighSky, Site, SkyParams, SunPosition, SunSource, SunTrack};
use std::f64::consts::PI;

use super::*;
use crate::dataset::{csv_string, header_line, write_dataset};
use crate::motion::{Imu, Motion, MotionKind};

/// 2014-06-21T02:00:00Z, the default scenario's start (10:00 in Changsha).
const T0: f64 = 1_403_316_000.0;

fn changsha() -> Site {
    Site::with_standard_atmosphere(28.2f64.to_radians(), 112.9f64.to_radians(), 50.0).unwrap()
}

fn sky(sun: SunSource, bands: SpectralBands) -> RayleighSky {
    RayleighSky::new(changsha(), sun, bands, SkyParams::default()).unwrap()
}

fn t0_utc() -> DateTime<Utc> {
    DateTime::from_timestamp(T0 as i64, 0).unwrap()
}

fn axis_diff_rad(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(PI);
    if d > PI / 2.0 { d - PI } else { d }
}

/// Same seed, same bytes at 1 and 3 threads (over more than one block, with every random
/// stream in use: sensor noise, vibration, sway, IMU noise), and a different seed differs.
#[test]
fn bytes_do_not_depend_on_the_thread_count() {
    let track = SunSource::Track(SunTrack::new(&changsha(), T0, T0 + 60.0, 69.0).unwrap());
    let light = sky(track.clone(), SpectralBands::uniform(420.0, 680.0, 4).unwrap());
    let sensor = Sensor::new(SensorParams { quadrature_rays: 16, ..presets::polns_xian2014() }).unwrap();
    let imu = Imu { pitch_bias_rad: 0.01, roll_bias_rad: 0.0, noise_rad: 0.002 };
    let motion =
        Motion::new(MotionKind::YawRate { rate_rad_per_s: 0.1 }, [0.3, 0.02, 0.0], 0.003, 0.01, imu, 5);
    let n = BLOCK_SAMPLES + 300;
    let input = |seed| SimInput {
        sensor: &sensor,
        light: &light,
        sun: Some(&track),
        motion: &motion,
        sampling: Sampling { rate_hz: 100.0, n_samples: n, seed },
        t0_unix_s: T0,
    };
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| csv_string(&input(seed), t0_utc()))
    };
    let one = run(1, 42);
    let three = run(3, 42);
    assert_eq!(one.lines().count() as u64, n + 1);
    assert!(one == three, "1 and 3 threads differ");
    assert_ne!(one, run(3, 43), "the seed matters");
    assert!(one.starts_with(&header_line(3)));
}

/// Ideal sensor under the Rayleigh sky: the LS solution of the voltages (skypol-solver, the
/// paper's eq. 6-9) agrees with phi_true (the zenith e-vector in the body frame) and d_true, for
/// several headings, tilts and times: to 1e-6 deg for the ideal pencil beam, and to 0.5 deg with
/// the preset's optics (10 deg collimator, 64 rays, wire grids, 4 bands; the wide field of view
/// averages the sky's pattern, which moves the apparent angle slightly and lowers the apparent d).
#[test]
fn phi_true_matches_the_solver_on_ideal_voltages() {
    let mut optics = SensorParams { noise: false, ..presets::polns_xian2014() };
    for u in &mut optics.units {
        u.log104 = skypol_sensor::Log104::ideal();
    }
    optics.adc.quantize = false;
    for (params, tol_deg, d_tol) in [(presets::ideal(), 1e-6, 1e-9), (optics, 0.5, 0.05)] {
        check_phi_true_against_solver(params, tol_deg, d_tol);
    }
}

fn check_phi_true_against_solver(params: SensorParams, tol_deg: f64, d_tol: f64) {
    let track = SunSource::Track(SunTrack::new(&changsha(), T0, T0 + 8.0 * 3600.0, 69.0).unwrap());
    let light = sky(track.clone(), SpectralBands::uniform(420.0, 680.0, 4).unwrap());
    let units: Vec<skypol_solver::PolOpUnit> = params
        .units
        .iter()
        .map(|u| skypol_solver::PolOpUnit {
            alpha1_rad: u.alpha_true_rad(0),
            alpha2_rad: u.alpha_true_rad(1),
        })
        .collect();
    let sensor = Sensor::new(params).unwrap();
    // Samples every 15 min over 8 h, each at a new turntable heading (steady during the scan,
    // so the channel scan's time offsets do not matter), tilted.
    let motion = Motion::new(
        MotionKind::Turntable { step_rad: 0.7, steps: 40, dwell_s: 900.0 },
        [0.2, 0.05, -0.08],
        0.0,
        0.0,
        Imu::default(),
        0,
    );
    let input = SimInput {
        sensor: &sensor,
        light: &light,
        sun: Some(&track),
        motion: &motion,
        sampling: Sampling { rate_hz: 1.0 / 900.0, n_samples: 33, seed: 1 },
        t0_unix_s: T0,
    };
    let rows = simulate(&input);
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for r in &rows {
        if r.flags != 0 {
            continue;
        }
        let sol =
            skypol_solver::solve(skypol_solver::Method::LeastSquares, &r.sample.volts_v, &units).unwrap();
        let err = axis_diff_rad(sol.phi_rad, r.sample.phi_true_rad).to_degrees();
        assert!(
            err.abs() < tol_deg,
            "t = {} s: solver {} vs truth {} deg",
            r.t_s,
            sol.phi_rad.to_degrees(),
            r.sample.phi_true_rad.to_degrees()
        );
        assert!((sol.d - r.sample.d_true).abs() < d_tol, "d {} vs {}", sol.d, r.sample.d_true);
        worst = worst.max(err.abs());
        checked += 1;
    }
    assert!(checked >= 25, "only {checked} unflagged samples");
    eprintln!("worst |phi_LS - phi_true| = {worst:e} deg over {checked} samples (tolerance {tol_deg})");
}

/// A level turntable under a fixed sun: phi_true grows by the rotation (heading clockwise,
/// body angles counter-clockwise, docs/CONVENTIONS.md), and rotation_deg follows the steps.
#[test]
fn turntable_rotation_moves_phi_by_the_same_angle() {
    let sun = SunSource::Fixed(SunPosition::new(40f64.to_radians(), 120f64.to_radians()).unwrap());
    let light = sky(sun.clone(), SpectralBands::single(550.0).unwrap());
    let sensor = Sensor::new(presets::ideal()).unwrap();
    let step = 9.2072f64.to_radians();
    let motion = Motion::new(
        MotionKind::Turntable { step_rad: step, steps: 20, dwell_s: 10.0 },
        [0.5, 0.0, 0.0],
        0.0,
        0.0,
        Imu::default(),
        0,
    );
    let input = SimInput {
        sensor: &sensor,
        light: &light,
        sun: Some(&sun),
        motion: &motion,
        sampling: Sampling { rate_hz: 1.0, n_samples: 200, seed: 1 },
        t0_unix_s: T0,
    };
    let rows = simulate(&input);
    let phi0 = rows[0].sample.phi_true_rad;
    for r in &rows {
        let k = (r.t_s / 10.0).floor();
        assert!((r.rotation_rad - k * step).abs() < 1e-12);
        assert!(axis_diff_rad(r.sample.phi_true_rad, phi0 + k * step).abs() < 1e-9, "t = {}", r.t_s);
        assert!((r.hpr_rad[0] - (0.5 + k * step)).abs() < 1e-12);
    }
}

/// The dataset on disk: header, one row per sample, manifest with the columns, the seed and the
/// flag counts; night gives flagged rows and finite volts.
#[test]
fn dataset_files_are_complete_and_night_is_flagged() {
    // 2014-06-21T14:00:00Z is 22:00 in Changsha: night.
    let t_night = T0 + 12.0 * 3600.0;
    let track = SunSource::Track(SunTrack::new(&changsha(), t_night, t_night + 10.0, 69.0).unwrap());
    let light = sky(track.clone(), SpectralBands::uniform(420.0, 680.0, 2).unwrap());
    let sensor = Sensor::new(presets::polns_xian2014()).unwrap();
    let motion = Motion::fixed(1.0);
    let input = SimInput {
        sensor: &sensor,
        light: &light,
        sun: Some(&track),
        motion: &motion,
        sampling: Sampling { rate_hz: 10.0, n_samples: 50, seed: 3 },
        t0_unix_s: t_night,
    };
    let dir = tempfile::tempdir().unwrap();
    let t0 = DateTime::from_timestamp(t_night as i64, 0).unwrap();
    let done = std::sync::atomic::AtomicU64::new(0);
    let s = write_dataset(dir.path(), &input, t0, serde_json::json!({"source": "test"}), &|n| {
        done.store(n, std::sync::atomic::Ordering::Relaxed)
    })
    .unwrap();
    assert_eq!(done.load(std::sync::atomic::Ordering::Relaxed), 50);
    assert_eq!((s.n_samples, s.n_flagged), (50, 50));
    let csv = std::fs::read_to_string(&s.samples_path).unwrap();
    let mut rdr = csv::Reader::from_reader(csv.as_bytes());
    let h = rdr.headers().unwrap().clone();
    for name in
        ["t_s", "v1_v", "v3_v", "phi_true_deg", "d_true", "heading_true_deg", "flags", "i32_a", "code2"]
    {
        assert!(h.iter().any(|c| c == name), "missing column {name}");
    }
    let v1 = h.iter().position(|c| c == "v1_v").unwrap();
    let fl = h.iter().position(|c| c == "flags").unwrap();
    let mut n = 0;
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let v: f64 = rec[v1].parse().unwrap();
        assert!(v.is_finite());
        let f: u32 = rec[fl].parse().unwrap();
        assert!(f & FLAG_SUN_DOWN != 0 && f & skypol_sensor::Flags::LOG104_UNDER_RANGE.0 != 0, "flags {f}");
        n += 1;
    }
    assert_eq!(n, 50);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&s.manifest_json).unwrap()).unwrap();
    assert_eq!(m["seed"], 3);
    assert_eq!(m["source"], "test");
    assert_eq!(m["n_samples"], 50);
    assert_eq!(m["flag_counts"]["sun_down"], 50);
    assert_eq!(m["columns"].as_array().unwrap().len(), h.len());
    assert!((m["sensor"]["units"][1]["alpha_nominal_deg"][0].as_f64().unwrap() - 60.0).abs() < 1e-12);
    assert!(m["skypol_version"].is_string());
    // No temporary files left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

/// The embedded default scenario builds (through `scenario::prepare`) and simulates in daylight
/// without flags; a scenario whose rate exceeds the channel scan is rejected naming the key.
#[test]
fn default_scenario_simulates_cleanly() {
    let scenario = crate::Scenario::default_scenario();
    let prep = crate::scenario::prepare(&scenario, "default", None).unwrap();
    let input = SimInput::of(&prep);
    let rows = simulate(&input);
    assert_eq!(rows.len() as u64, prep.sampling.n_samples);
    assert!(rows.iter().all(|r| r.flags == 0), "flagged rows in the default scenario");
    assert!(rows.iter().all(|r| r.sample.volts_v.iter().all(|v| v.is_finite() && v.abs() < 1.0)));
    // The yaw rate turns the heading: 4 deg/s over the run.
    let last = rows.last().unwrap();
    assert!((last.rotation_rad.to_degrees() - 4.0 * last.t_s).abs() < 1e-9);
    let mut bad = scenario.clone();
    bad.sampling.rate_hz = 500.0;
    let e = crate::scenario::prepare(&bad, "bad.toml", None).err().unwrap();
    assert_eq!((e.source.as_str(), e.key.as_str()), ("bad.toml", "sampling.rate_hz"));
}
