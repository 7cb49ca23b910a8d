//! The sensor and its per-sample pipeline: light field -> rays -> polarizers -> photodiode
//! currents -> LOG104 -> AD7734.
//!
//! ## Per sample (`Sensor::sample_into`)
//!
//! 1. Channel scan: unit `i` is converted on chip `i / 4`, slot `i % 4`, at
//!    `t + (slot + 1/2) t_conv` (AD7734 continuous mode converts its channels in turn); the
//!    attitude is taken at each channel's time, so a rotating sensor sees each unit at a slightly
//!    different heading. The light field itself is evaluated at the scan start `t` (the sun moves
//!    ~4e-3 deg/s, i.e. < 1e-4 deg within a scan).
//! 2. Rays: units with the same boresight share one [`ConeRule`]; for each distinct (rule,
//!    attitude) the world rays are evaluated once with [`LightField::eval_batch_weighted`] (for a static
//!    sensor: once per sample for all units).
//! 3. Per ray and band: with `c0_b = R_b w_b (T_max + T_min)/2` and `c1_b = R_b w_b (T_max -
//!    T_min)/2`, the ray's contributions `A = sum_b c0_b S0_b`, `B1 = sum_b c1_b S1_b`,
//!    `B2 = sum_b c1_b S2_b` are shared by all diodes; a diode whose axis projects at angle theta
//!    in the ray's Stokes basis receives `A + B1 cos 2theta + B2 sin 2theta` (first row of the
//!    rotated diattenuator, Mitsuba 3 `mueller.h`), computed without trigonometry from the axis'
//!    components on the basis. The current is `K area sum_r w_r (...) + I_dark`.
//! 4. Noise (if on), then LOG104, then AD7734 (see their modules). Random draws per unit, in this
//!    order: diode 1, diode 2, LOG104, ADC (standard normals).
//!
//! No allocation per ray or per sample: all buffers live in a [`Workspace`] and the [`Sample`].

use glam::{DMat3, DQuat, DVec3, DVec4};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use skypol_polar::{LightField, SpectralBands, Stokes, WeightedBatch, wrap_half_turn_rad};
use skypol_vmath::Isa;

use crate::ad7734::{Ad7734, CHANNELS_PER_CHIP, MAX_CONVERSION_RATE_HZ};
use crate::error::SensorError;
use crate::geometry::{PolOpUnit, heading_of};
use crate::photodiode::Photodiode;
use crate::polarizer::WireGrid;
use crate::projection::{Rays, diode_power};
use crate::quadrature::{Aperture, ConeRule};
use crate::sample::{Flags, Sample};

/// Everything that defines a sensor (plain data; validated by [`Sensor::new`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SensorParams {
    /// The POL-OP units (at least 2).
    pub units: Vec<PolOpUnit>,
    /// Half-angle of each photodiode's field of view (the cut-off for the collimator), rad.
    pub fov_half_angle_rad: f64,
    /// Angular profile of the apertures.
    pub aperture: Aperture,
    /// Requested rays per field of view (the rule's actual count: [`ConeRule`]).
    pub quadrature_rays: usize,
    /// The polarizer model (all polarizers alike).
    pub polarizer: WireGrid,
    /// The photodiode model (all diodes alike except their gain factors).
    pub photodiode: Photodiode,
    /// The ADC.
    pub adc: Ad7734,
    /// Random noise on (photodiode, LOG104, ADC).
    pub noise: bool,
}

/// A validated sensor with its precomputed ray sets.
#[derive(Clone, Debug)]
pub struct Sensor {
    params: SensorParams,
    rules: Vec<ConeRule>,
    unit_rule: Vec<usize>,
    axes_body: Vec<[DVec3; 2]>,
    /// Kernel level of the per-diode projection ([`crate::projection`]; all give the same bits).
    isa: Isa,
}

/// Reusable buffers of [`Sensor::sample_into`] (one per thread).
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    band_key: Vec<f64>,
    c_resp: Vec<f64>,
    c0: Vec<f64>,
    c1: Vec<f64>,
    views: Vec<DVec3>,
    batch: WeightedBatch,
    bore: Vec<DVec4>,
    evals: Vec<RayEval>,
    n_evals: usize,
}

/// One evaluated ray set: per-ray basis and band-summed contributions.
#[derive(Clone, Debug, Default)]
struct RayEval {
    rule: usize,
    attitude: DQuat,
    /// Components of each ray's Stokes basis axis x (structure of arrays).
    bx: [Vec<f64>; 3],
    /// Components of each ray's second basis axis y = k x x.
    by: [Vec<f64>; 3],
    a: Vec<f64>,
    b1: Vec<f64>,
    b2: Vec<f64>,
}

fn check(ok: bool, key: &str, value: impl std::fmt::Display, allowed: &str) -> Result<(), SensorError> {
    if ok { Ok(()) } else { Err(SensorError::new(key, value, allowed)) }
}

impl Sensor {
    /// Validates the parameters and precomputes the ray sets.
    pub fn new(params: SensorParams) -> Result<Self, SensorError> {
        let p = &params;
        check(p.units.len() >= 2, "units", p.units.len(), "at least 2 POL-OP units")?;
        let f = p.fov_half_angle_rad;
        check(f > 0.0 && f < 0.5 * std::f64::consts::PI, "fov_half_angle_rad", f, "must be in (0, pi/2)")?;
        check(p.quadrature_rays >= 1, "quadrature_rays", p.quadrature_rays, "must be >= 1")?;
        let t = &p.polarizer.t_max;
        let (lo, hi) = t.value_range();
        check(
            t.is_well_formed() && lo > 0.0 && hi <= 1.0,
            "polarizer.t_max",
            format!("[{lo}, {hi}]"),
            "transmittances must be in (0, 1]",
        )?;
        let e = &p.polarizer.extinction_ratio;
        let (lo, _) = e.value_range();
        check(
            !e.knots.is_empty() && lo >= 1.0 && !lo.is_nan(),
            "polarizer.extinction_ratio",
            lo,
            "must be >= 1",
        )?;
        let r = &p.photodiode.responsivity_a_per_w;
        check(
            r.is_well_formed() && r.value_range().0 >= 0.0,
            "photodiode.responsivity",
            r.value_range().0,
            "must be finite and >= 0",
        )?;
        let pd = &p.photodiode;
        check(pd.area_m2 > 0.0 && pd.area_m2.is_finite(), "photodiode.area_m2", pd.area_m2, "must be > 0")?;
        check(
            pd.dark_current_a >= 0.0 && pd.dark_current_a.is_finite(),
            "photodiode.dark_current_a",
            pd.dark_current_a,
            "must be >= 0",
        )?;
        check(
            pd.noise_bandwidth_hz > 0.0 && pd.noise_bandwidth_hz.is_finite(),
            "photodiode.noise_bandwidth_hz",
            pd.noise_bandwidth_hz,
            "must be > 0",
        )?;
        check(
            pd.shunt_resistance_ohm > 0.0,
            "photodiode.shunt_resistance_ohm",
            pd.shunt_resistance_ohm,
            "must be > 0",
        )?;
        check(pd.temperature_k > 0.0, "photodiode.temperature_k", pd.temperature_k, "must be > 0")?;
        let a = &p.adc;
        check(
            a.conversion_rate_hz > 0.0 && a.conversion_rate_hz <= MAX_CONVERSION_RATE_HZ,
            "adc.conversion_rate_hz",
            a.conversion_rate_hz,
            "must be in (0, 15400] Hz (AD7734)",
        )?;
        check(a.offset_error_v.is_finite(), "adc.offset_error_v", a.offset_error_v, "must be finite")?;
        check(
            a.gain_error.is_finite() && a.gain_error > -1.0,
            "adc.gain_error",
            a.gain_error,
            "must be > -1",
        )?;
        if let Some(n) = a.noise_override_v {
            check(n >= 0.0 && n.is_finite(), "adc.noise_override_v", n, "must be >= 0")?;
        }
        for (i, u) in p.units.iter().enumerate() {
            let k = i + 1;
            for j in 0..2 {
                check(
                    u.alpha_nominal_rad[j].is_finite(),
                    &format!("units[{k}].alpha_nominal_rad[{}]", j + 1),
                    u.alpha_nominal_rad[j],
                    "must be finite",
                )?;
                check(
                    u.alpha_error_rad[j].is_finite(),
                    &format!("units[{k}].alpha_error_rad[{}]", j + 1),
                    u.alpha_error_rad[j],
                    "must be finite",
                )?;
                check(
                    u.gain[j] > 0.0 && u.gain[j].is_finite(),
                    &format!("units[{k}].gain[{}]", j + 1),
                    u.gain[j],
                    "must be > 0",
                )?;
                check(
                    u.log104.bias_current_a[j].is_finite(),
                    &format!("units[{k}].log104.bias_current_a[{}]", j + 1),
                    u.log104.bias_current_a[j],
                    "must be finite",
                )?;
            }
            let b = u.boresight_body;
            check(
                b.is_finite() && b.length() > 1e-12,
                &format!("units[{k}].boresight_body"),
                b,
                "must be a finite non-zero vector",
            )?;
            let l = &u.log104;
            check(
                l.scale_error.is_finite() && l.scale_error > -1.0,
                &format!("units[{k}].log104.scale_error"),
                l.scale_error,
                "must be > -1",
            )?;
            check(
                l.offset_v.is_finite(),
                &format!("units[{k}].log104.offset_v"),
                l.offset_v,
                "must be finite",
            )?;
            check(
                l.log_conformity.is_finite() && l.log_conformity >= 0.0,
                &format!("units[{k}].log104.log_conformity"),
                l.log_conformity,
                "must be >= 0",
            )?;
            check(
                l.output_noise_v.is_finite() && l.output_noise_v >= 0.0,
                &format!("units[{k}].log104.output_noise_v"),
                l.output_noise_v,
                "must be >= 0",
            )?;
        }
        // One rule per distinct boresight.
        let mut rules: Vec<ConeRule> = Vec::new();
        let mut bores: Vec<DVec3> = Vec::new();
        let mut unit_rule = Vec::with_capacity(p.units.len());
        for u in &p.units {
            let b = u.boresight_body.normalize();
            let idx = match bores.iter().position(|x| (*x - b).length() < 1e-15) {
                Some(i) => i,
                None => {
                    bores.push(b);
                    rules.push(ConeRule::new(b, f, p.aperture, p.quadrature_rays));
                    rules.len() - 1
                }
            };
            unit_rule.push(idx);
        }
        let axes_body = p.units.iter().map(|u| [u.axis_body(0), u.axis_body(1)]).collect();
        Ok(Self { params, rules, unit_rule, axes_body, isa: Isa::detect() })
    }

    /// The parameters.
    pub fn params(&self) -> &SensorParams {
        &self.params
    }

    /// Number of POL-OP units (= ADC channels).
    pub fn n_units(&self) -> usize {
        self.params.units.len()
    }

    /// The ray set used by unit `i` (0-based).
    pub fn rule_of_unit(&self, i: usize) -> &ConeRule {
        &self.rules[self.unit_rule[i]]
    }

    /// Offset of unit `i`'s conversion from the scan start, s (chip `i / 4`, slot `i % 4`;
    /// more than four units are spread over several AD7734s scanning in parallel).
    pub fn channel_offset_s(&self, i: usize) -> f64 {
        self.params.adc.slot_time_s(i % CHANNELS_PER_CHIP)
    }

    /// Checks that a sample rate leaves time for the channel scan: the period must be at least
    /// `min(N, 4) x conversion time` (AD7734 continuous mode).
    pub fn check_sample_rate(&self, rate_hz: f64) -> Result<(), SensorError> {
        let scan = self.params.adc.scan_time_s(self.n_units());
        let max_rate = 1.0 / scan;
        check(
            rate_hz > 0.0 && rate_hz.is_finite() && rate_hz <= max_rate * (1.0 + 1e-12),
            "sample_rate_hz",
            rate_hz,
            &format!(
                "must be in (0, {max_rate}] Hz: {} channels per AD7734 at {} Hz conversion rate take {} ms per scan",
                self.n_units().min(CHANNELS_PER_CHIP),
                self.params.adc.conversion_rate_hz,
                scan * 1e3
            ),
        )
    }

    /// A fresh sample of the right size for this sensor.
    pub fn new_sample(&self) -> Sample {
        Sample::with_units(self.n_units())
    }

    /// Convenience wrapper around [`Sensor::sample_into`] that allocates.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        light: &dyn LightField,
        attitude_at: impl Fn(f64) -> DQuat,
        t_unix_s: f64,
        rng: &mut R,
    ) -> Sample {
        let mut ws = Workspace::default();
        let mut out = self.new_sample();
        self.sample_into(light, attitude_at, t_unix_s, rng, &mut ws, &mut out);
        out
    }

    fn prepare_bands(&self, bands: &SpectralBands, ws: &mut Workspace) {
        let wl = bands.wavelengths_nm();
        let w = bands.weights_nm();
        let same = ws.band_key.len() == 2 * wl.len()
            && ws.band_key[..wl.len()] == *wl
            && ws.band_key[wl.len()..] == *w;
        if same {
            return;
        }
        ws.band_key.clear();
        ws.band_key.extend_from_slice(wl);
        ws.band_key.extend_from_slice(w);
        ws.c_resp.clear();
        ws.c0.clear();
        ws.c1.clear();
        for (l, wt) in wl.iter().zip(w) {
            let r = self.params.photodiode.responsivity_a_per_w.at(*l) * wt;
            let (tmax, tmin) = self.params.polarizer.transmittances(*l);
            ws.c_resp.push(r);
            ws.c0.push(0.5 * r * (tmax + tmin));
            ws.c1.push(0.5 * r * (tmax - tmin));
        }
    }

    /// Index into `ws.evals` of the evaluated ray set for `rule` at `attitude`, evaluating it if
    /// needed.
    fn ray_eval(
        &self,
        light: &dyn LightField,
        t: f64,
        rule: usize,
        attitude: DQuat,
        ws: &mut Workspace,
    ) -> usize {
        if let Some(k) = ws.evals[..ws.n_evals].iter().position(|e| e.rule == rule && e.attitude == attitude)
        {
            return k;
        }
        let r = &self.rules[rule];
        let m = DMat3::from_quat(attitude);
        ws.views.clear();
        ws.views.extend(r.dirs.iter().map(|d| m * *d));
        let nb = light.bands().len();
        light.eval_batch_weighted(t, &ws.views, &ws.c0[..nb], &ws.c1[..nb], &mut ws.batch);
        if ws.evals.len() == ws.n_evals {
            ws.evals.push(RayEval::default());
        }
        let k = ws.n_evals;
        ws.n_evals += 1;
        let e = &mut ws.evals[k];
        e.rule = rule;
        e.attitude = attitude;
        let n = r.len();
        for c in e.bx.iter_mut().chain(e.by.iter_mut()) {
            c.resize(n, 0.0);
        }
        let [bx0, bx1, bx2] = &mut e.bx;
        let [by0, by1, by2] = &mut e.by;
        for (i, (v, x)) in ws.views.iter().zip(&ws.batch.basis_x[..n]).enumerate() {
            // Propagation k = -view; second basis axis y = k x x.
            let y = (-*v).cross(*x);
            (bx0[i], bx1[i], bx2[i]) = (x.x, x.y, x.z);
            (by0[i], by1[i], by2[i]) = (y.x, y.y, y.z);
        }
        // a = sum_b c0_b S0_b, b1 = sum_b c1_b S1_b, b2 = sum_b c1_b S2_b (band-integrated by the
        // light field itself: the spectral vectors are never stored). Taken over by swapping
        // buffers (the light field refills the workspace's on the next call).
        std::mem::swap(&mut e.a, &mut ws.batch.s0);
        std::mem::swap(&mut e.b1, &mut ws.batch.s1);
        std::mem::swap(&mut e.b2, &mut ws.batch.s2);
        for c in [&mut e.a, &mut e.b1, &mut e.b2] {
            c.truncate(n);
        }
        k
    }

    /// Simulates one sample starting at `t_unix_s` (module docs). `attitude_at(t)` gives the
    /// body -> world attitude at time `t` (s since the Unix epoch). All buffers are reused.
    pub fn sample_into<R: Rng + ?Sized>(
        &self,
        light: &dyn LightField,
        attitude_at: impl Fn(f64) -> DQuat,
        t_unix_s: f64,
        rng: &mut R,
        ws: &mut Workspace,
        out: &mut Sample,
    ) {
        let p = &self.params;
        let n = self.n_units();
        if out.codes.len() != n {
            *out = Sample::with_units(n);
        }
        self.prepare_bands(light.bands(), ws);
        ws.n_evals = 0;
        out.t_unix_s = t_unix_s;
        out.flags = Flags::NONE;

        // Truth along the body-z boresight at the scan start.
        let q0 = attitude_at(t_unix_s);
        out.heading_rad = heading_of(q0);
        let view = q0 * DVec3::Z;
        ws.bore.resize(light.bands().len(), DVec4::ZERO);
        let basis = light.eval(t_unix_s, view, &mut ws.bore);
        let mut s = DVec4::ZERO;
        for (sb, r) in ws.bore.iter().zip(&ws.c_resp) {
            s += *sb * *r;
        }
        let st = Stokes { s, basis_x: basis, propagation: -view };
        if s.x > 0.0 {
            let e_body = q0.inverse() * st.e_vector();
            out.phi_true_rad = wrap_half_turn_rad(e_body.y.atan2(e_body.x));
            out.d_true = st.dolp();
        } else {
            out.phi_true_rad = 0.0;
            out.d_true = 0.0;
            out.flags.insert(Flags::NO_LIGHT);
        }

        let pd = &p.photodiode;
        for i in 0..n {
            let unit = &p.units[i];
            let t_ch = t_unix_s + self.channel_offset_s(i);
            out.channel_t_unix_s[i] = t_ch;
            let q = attitude_at(t_ch);
            let rule = self.unit_rule[i];
            let k = self.ray_eval(light, t_unix_s, rule, q, ws);
            let e = &ws.evals[k];
            let rays = Rays {
                w: &self.rules[rule].weights_sr,
                bx: [&e.bx[0], &e.bx[1], &e.bx[2]],
                by: [&e.by[0], &e.by[1], &e.by[2]],
                a: &e.a,
                b1: &e.b1,
                b2: &e.b2,
            };
            let mut currents = [0.0; 2];
            for (j, current_out) in currents.iter_mut().enumerate() {
                let axis = q * self.axes_body[i][j];
                let power = diode_power(self.isa, axis, &rays);
                let mut current = unit.gain[j] * pd.area_m2 * power + pd.dark_current_a;
                if p.noise {
                    let z: f64 = StandardNormal.sample(rng);
                    current += pd.noise_std_a(current) * z;
                }
                *current_out = current;
            }
            out.currents_a[i] = currents;
            let (mut v, status) = unit.log104.output_v(currents[0], currents[1]);
            if status.under_range {
                out.flags.insert(Flags::LOG104_UNDER_RANGE);
            }
            if status.over_range {
                out.flags.insert(Flags::LOG104_OVER_RANGE);
            }
            let z_adc = if p.noise {
                let z: f64 = StandardNormal.sample(rng);
                v += unit.log104.output_noise_v * z;
                StandardNormal.sample(rng)
            } else {
                0.0
            };
            out.log_out_v[i] = v;
            let c = p.adc.convert(v, z_adc);
            out.codes[i] = c.code;
            out.volts_v[i] = c.volts;
            if c.overrange {
                out.flags.insert(Flags::ADC_OVERRANGE);
            }
        }
    }
}
