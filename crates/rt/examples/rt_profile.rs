//! Profiling harness for the radiative-transfer solver: the 8-band molecular solution of the
//! `rt` bench (N = 8, 8 layers, 64 exact view zeniths, pseudo-spherical, sun zenith 60 deg,
//! albedo 0.2), one band after the other on one thread, repeated; and the particle sky of
//! issue 14's benchmark (`particles`): the OPAC continental aerosol at AOD 0.4 (550 nm,
//! Angstrom law from the Mie extinction) on the same 8 bands with `n_layers` = 8 (17 layers with
//! the aerosol's own; 11 before the layering of docs/PHYSICS.md sec. 6.8), a solver per band by
//! `RtSolver::new_mixed` as the sky crate builds them, then one solution per band, the bands in
//! parallel (rayon's pool); Mie is computed once before the clock starts.
//!
//! ```text
//! rt_profile solve REPS [N]     # REPS x 8 band solutions (solver built once)
//! rt_profile new REPS [N]       # REPS x RtSolver::new (phase kernels)
//! rt_profile particles REPS [N] # REPS x (8 particle solvers + 8 solutions); prints the times
//! rt_profile compare 0 [N]       # the particle sky of the options below against the defaults
//! # options (all modes): RT_THIN_RATIO=x (thin_layer_ratio), RT_SCALAR_ABOVE=m
//! # (scalar_above_m), RT_FOURIER_TOL=t (fourier_tolerance); RT_REF_THIN_RATIO=x the
//! # reference's thin_layer_ratio in `compare`; RT_PROFILE_TERMS=1 prints, per
//! # band and Fourier term of `particles`, max |term| / |I of term 0| over the view zeniths
//! cargo build --release -p skypol-rt --example rt_profile
//! valgrind --tool=callgrind --toggle-collect='*RtSolver*solve*' target/release/examples/rt_profile solve 2
//! # Ir per 8-band solution = Collected / REPS (valgrind hides AVX-512: this is the AVX2 build)
//! /usr/bin/time -f %U target/release/examples/rt_profile solve 50   # CPU s / REPS
//! ```
use skypol_rt::aerosol::{AerosolMixture, ParticleOptics, band_optical_depth};
use skypol_rt::atmosphere::{Particles, Profile, mixed_layers, molecular_layers};
use skypol_rt::{
    BeamGeometry, GreekCoefficients, Layer, Polarization, RadianceTable, RtSolver, SolverSettings,
};
use std::time::Instant;

/// The settings of the run: `reference` with the options of the environment
/// (`RT_THIN_RATIO`, `RT_SCALAR_ABOVE`, `RT_FOURIER_TOL`).
fn variant(reference: &SolverSettings) -> SolverSettings {
    let env = |k: &str| std::env::var(k).ok();
    let mut s = reference.clone();
    if let Some(v) = env("RT_THIN_RATIO") {
        s.thin_layer_ratio = v.parse().expect("RT_THIN_RATIO");
    }
    if let Some(v) = env("RT_SCALAR_ABOVE") {
        s.scalar_above_m = Some(v.parse().expect("RT_SCALAR_ABOVE"));
    }
    if let Some(v) = env("RT_FOURIER_TOL") {
        s.fourier_tolerance = Some(v.parse().expect("RT_FOURIER_TOL"));
    }
    s
}

/// The particle sky of `particles` for band `b` (400 + 50 b nm, continental AOD 0.4) from its
/// Mie optics (`optics`, and `at_550` for the AOD): the solver and its layers.
fn band_solver(
    settings: &SolverSettings,
    g: &GreekCoefficients,
    b: usize,
    optics: &ParticleOptics,
    at_550: &ParticleOptics,
    scale_height_m: f64,
) -> (RtSolver, Vec<Layer>) {
    let parts = [Particles {
        optics,
        optical_depth: band_optical_depth(0.4, None, optics, at_550),
        profile: Profile::Exponential { scale_height_m },
    }];
    let atm = mixed_layers(TAU[b], g, 8, 0.0, &parts);
    let grid = RadianceTable::grid_mu(64);
    let s = RtSolver::new_mixed(settings.clone(), &atm.components, &atm.mixtures, &grid).expect("solver");
    (s, atm.layers)
}

/// [`band_solver`] with the band's Mie optics computed here.
fn particle_band(settings: &SolverSettings, g: &GreekCoefficients, b: usize) -> (RtSolver, Vec<Layer>) {
    let mix = AerosolMixture::preset("continental").expect("preset");
    let optics = mix.optics(400.0 + 50.0 * b as f64).expect("mie");
    band_solver(settings, g, b, &optics, &mix.optics(550.0).expect("mie"), mix.scale_height_m)
}

/// `compare`: the downward sky at the ground of `settings` against `reference` on the
/// particle sky, per band: the largest |dI| / I, |dQ| / I, |dU| / I, |dDoP| and |dAoP| (deg,
/// where the reference DoP > 1 %) over the 64 view zeniths x azimuths 0, 2.5, .., 180 deg
/// (plus the flux differences), and the CPU-independent term counts.
fn compare(reference: &SolverSettings, settings: &SolverSettings, g: &GreekCoefficients) {
    use rayon::prelude::*;
    let mu0 = 60f64.to_radians().cos();
    println!("variant: {settings:?}");
    let rows: Vec<String> = (0..8)
        .into_par_iter()
        .map(|b| {
            let (s_ref, layers) = particle_band(reference, g, b);
            let (s_var, _) = particle_band(settings, g, b);
            let a = s_ref.solve(&layers, 0.2, mu0, 1.0).expect("solve");
            let v = s_var.solve(&layers, 0.2, mu0, 1.0).expect("solve");
            let (mut di, mut dq, mut du, mut ddop, mut daop) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
            let mut at = (0.0, 0.0);
            for iu in 0..a.user_mu.len() {
                for k in 0..=72 {
                    let phi = (2.5 * k as f64).to_radians();
                    let (x, y) = (a.ground_down(iu, phi), v.ground_down(iu, phi));
                    let e = ((y[0] - x[0]) / x[0]).abs();
                    if e > di {
                        di = e;
                        at = (a.user_mu[iu], 2.5 * k as f64);
                    }
                    dq = dq.max(((y[1] - x[1]) / x[0]).abs());
                    du = du.max(((y[2] - x[2]) / x[0]).abs());
                    let dop = |s: [f64; 4]| s[1].hypot(s[2]) / s[0];
                    let aop = |s: [f64; 4]| 0.5 * s[2].atan2(s[1]).to_degrees();
                    ddop = ddop.max((dop(y) - dop(x)).abs());
                    if dop(x) > 0.01 {
                        let mut d = (aop(y) - aop(x)).abs();
                        if d > 90.0 {
                            d = 180.0 - d;
                        }
                        daop = daop.max(d);
                    }
                }
            }
            let fl = |f: &skypol_rt::Fluxes| f.down_diffuse_ground;
            format!(
                "band {b}: terms {}/{}  dI/I {di:.2e} (mu {:.3}, phi {:.1})  dQ/I {dq:.2e}  dU/I {du:.2e}  dDoP {ddop:.2e}  dAoP {daop:.2e} deg  dF_dn/F {:.1e}",
                v.terms.len(),
                a.terms.len(),
                at.0,
                at.1,
                (fl(&v.fluxes) - fl(&a.fluxes)) / fl(&a.fluxes)
            )
        })
        .collect();
    for r in rows {
        println!("{r}");
    }
}

/// Sea-level Rayleigh optical depths at 400, 450, ..., 750 nm (as the `rt` bench).
const TAU: [f64; 8] = [0.3588, 0.2213, 0.1434, 0.0973, 0.0684, 0.0495, 0.0367, 0.0278];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("solve", String::as_str);
    let reps: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(10);
    let n: usize = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(8);
    let reference = SolverSettings {
        streams_per_hemisphere: n,
        polarization: Polarization::Iqu,
        geometry: BeamGeometry::PseudoSpherical { earth_radius_m: 6371e3 },
        delta_m: true,
        thin_layer_ratio: 1e-2,
        scalar_above_m: None,
        fourier_tolerance: None,
    };
    let settings = variant(&reference);
    let g = GreekCoefficients::rayleigh(0.0279).expect("rayleigh");
    let grid = RadianceTable::grid_mu(64);
    let mu0 = 60f64.to_radians().cos();
    let atmospheres: Vec<Vec<Layer>> = TAU.iter().map(|&t| molecular_layers(t, 8, 0.0, 0, 1.0)).collect();
    let mut acc = 0.0;
    let mut hash = 0u64;
    match mode {
        "compare" => {
            let mut reference = reference.clone();
            if let Ok(v) = std::env::var("RT_REF_THIN_RATIO") {
                reference.thin_layer_ratio = v.parse().expect("RT_REF_THIN_RATIO");
            }
            compare(&reference, &settings, &g);
            return;
        }
        "particles" => {
            let mix = AerosolMixture::preset("continental").expect("preset");
            let wl: Vec<f64> = (0..8).map(|k| 400.0 + 50.0 * k as f64).collect();
            let optics: Vec<ParticleOptics> = wl.iter().map(|&l| mix.optics(l).expect("mie")).collect();
            let at_550 = mix.optics(550.0).expect("mie");
            let (mut t_new, mut t_solve) = (0.0, 0.0);
            for _ in 0..reps {
                use rayon::prelude::*;
                let t0 = Instant::now();
                let built: Vec<(RtSolver, Vec<Layer>)> = (0..8)
                    .into_par_iter()
                    .map(|b| band_solver(&settings, &g, b, &optics[b], &at_550, mix.scale_height_m))
                    .collect();
                let t1 = Instant::now();
                let sols: Vec<_> =
                    built.par_iter().map(|(s, l)| s.solve(l, 0.2, mu0, 1.0).expect("solve")).collect();
                let t2 = Instant::now();
                t_new += (t1 - t0).as_secs_f64();
                t_solve += (t2 - t1).as_secs_f64();
                if std::env::var_os("RT_PROFILE_TERMS").is_some() {
                    // per band, per Fourier term: max over user cosines and components of
                    // |term| / |I of term 0| (down at the ground and up at the top)
                    for (b, sol) in sols.iter().enumerate() {
                        let rel: Vec<String> = sol
                            .terms
                            .iter()
                            .map(|t| {
                                let t0 = &sol.terms[0];
                                let r = (0..sol.user_mu.len())
                                    .flat_map(|iu| {
                                        let (a, b0) = (&t.down_ground, &t0.down_ground);
                                        let (c, d0) = (&t.up_toa, &t0.up_toa);
                                        (0..t.ns).map(move |s| {
                                            (a[iu * t.ns + s] / b0[iu * t0.ns])
                                                .abs()
                                                .max((c[iu * t.ns + s] / d0[iu * t0.ns]).abs())
                                        })
                                    })
                                    .fold(0.0, f64::max);
                                format!("{r:.1e}")
                            })
                            .collect();
                        println!("band {b}: {}", rel.join(" "));
                    }
                }
                for sol in &sols {
                    for t in &sol.terms {
                        for v in t.down_ground.iter().chain(&t.up_toa) {
                            hash = hash.rotate_left(5) ^ v.to_bits();
                        }
                    }
                    acc += sol.terms[0].down_ground[0];
                }
            }
            let r = reps as f64;
            println!(
                "N = {n}: solvers {:.1} ms, solutions {:.1} ms (wall, per 8 bands)",
                1e3 * t_new / r,
                1e3 * t_solve / r
            );
        }
        "new" => {
            for _ in 0..reps {
                let s = RtSolver::new(settings.clone(), std::slice::from_ref(&g), &grid).expect("solver");
                acc += s.user_mu()[0];
            }
        }
        _ => {
            let s = RtSolver::new(settings, std::slice::from_ref(&g), &grid).expect("solver");
            for _ in 0..reps {
                for l in &atmospheres {
                    let sol = s.solve(l, 0.2, mu0, 1.0).expect("solve");
                    // a checksum of every bit of the solution (to compare builds)
                    for t in &sol.terms {
                        for v in t.down_ground.iter().chain(&t.up_toa) {
                            hash = hash.rotate_left(5) ^ v.to_bits();
                        }
                    }
                    acc += sol.terms[0].down_ground[0];
                }
            }
        }
    }
    println!("{acc:.17e} {hash:016x}");
}
