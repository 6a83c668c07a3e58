//! LISA MDAL loop quantities (LISA.md sections 4-5): the eq. 34 noise budget, the margin
//! against the TDI capability, the Doppler pulling responses `Y_pm` (eq. 25) and the
//! lock-acquisition step/ramp/parabola responses (eqs. 30-33) in time.
//!
//! **Time responses** are computed by the Fourier-series inversion of the Laplace transform
//! (Dubner & Abate 1968; Crump 1976) on the exact transfer function (delays included):
//! `y(t) = (e^{sigma t}/T) [F(sigma)/2 + sum_k Re(F(sigma + i k pi/T) e^{i k pi t/T})]`
//! for `0 <= t < 2T`. Its error is the alias `sum_n e^{-2 n sigma T} y(t + 2 n T)`: with
//! `T = 2 t_max` and `sigma T = 18.4` it is `1e-8` of the later response, while the factor
//! `e^{sigma t} <= e^{9.2}` (1e4) on the truncation error is held down by Lanczos sigma factors
//! (which smooth the result over about `2T/N`: 26 s for 20 days and `N = 2^18`). The sum is
//! one real FFT.

use crate::requirements::Curve;
use crate::sensor::{AnySensor, TwoArmLoop};
use num_complex::Complex64;
use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The noise sources of eq. 34 (LISA.md section 4, white paper Table 6).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MdalNoise {
    /// Free-running laser ASD at 1 Hz (Hz/sqrt(Hz)), falling as `1/f`.
    pub laser_at_1hz: f64,
    /// Shot noise per phasemeter (cycles/sqrt(Hz)), white.
    pub shot_cycles: f64,
    /// Phasemeters per arm signal (the master's and the transponder's: 2).
    pub phasemeters_per_arm: f64,
    /// Clock fractional-frequency ASD at 1 Hz (1/sqrt(Hz)), `~ f^-1/2`, per spacecraft.
    pub clock_y_at_1hz: f64,
    /// Heterodyne (Doppler) frequency of arm 13 and arm 12 (Hz).
    pub doppler_hz: [f64; 2],
    /// Spacecraft motion (cycles/sqrt(Hz)) below the corner.
    pub motion_cycles: f64,
    /// Motion's corner (Hz): shape `sqrt(1 + (f/corner)^4)` as extracted (unverified).
    pub motion_corner_hz: f64,
}

impl Default for MdalNoise {
    fn default() -> Self {
        MdalNoise {
            laser_at_1hz: 30e3,
            shot_cycles: 10e-6,
            phasemeters_per_arm: 2.0,
            clock_y_at_1hz: 2.4e-12,
            doppler_hz: [15e6, -14e6],
            motion_cycles: 2.5e-3,
            motion_corner_hz: 0.3,
        }
    }
}

/// The locked laser noise of eq. 34 at one frequency, each source through its path
/// (Hz/sqrt(Hz)); sources add in quadrature, the two arms' sensing noises are independent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BudgetPoint {
    /// Frequency (Hz).
    pub f: f64,
    /// Laser noise through `1/(1 + L)`.
    pub laser: f64,
    /// Shot noise through `G/(1 + L) S_M`.
    pub shot: f64,
    /// Clock noise through the heterodyne frequency.
    pub clock: f64,
    /// Spacecraft motion.
    pub motion: f64,
    /// Quadrature sum.
    pub total: f64,
}

/// Eq. 34 for `lp` at `f`: `nu_out = nu_L/(1 + L) - G/(1 + L) S_M [N_shot + N_clock + N_motion]`.
/// Sensing noises are converted to frequency (`2 pi f` times cycles); the clock term of arm
/// `1j` is `|Delta_1j| sqrt(2) y(f)` Hz/sqrt(Hz) (`y_1`, `y_j` independent).
pub fn mdal_budget(lp: &TwoArmLoop, n: &MdalNoise, f: f64) -> BudgetPoint {
    let (g, [a, b], _, l) = lp.parts_hz(f);
    let cl = 1.0 / (1.0 + l);
    let gc = (g * cl).norm();
    let w = 2.0 * PI * f;
    let shot = w * n.shot_cycles * n.phasemeters_per_arm.sqrt();
    let motion = crate::noise::motion::frequency_noise_hz(n.motion_cycles, n.motion_corner_hz, f);
    let clock = n
        .doppler_hz
        .map(|d| crate::noise::clock::beat_noise_hz(d, n.clock_y_at_1hz, f));
    let (a2, b2) = (a.norm_sqr(), b.norm_sqr());
    let path = |x13: f64, x12: f64| gc * (a2 * x13 * x13 + b2 * x12 * x12).sqrt();
    let p = BudgetPoint {
        f,
        laser: n.laser_at_1hz / f * cl.norm(),
        shot: path(shot, shot),
        clock: path(clock[0], clock[1]),
        motion: path(motion, motion),
        total: 0.0,
    };
    BudgetPoint {
        total: (p.laser.powi(2) + p.shot.powi(2) + p.clock.powi(2) + p.motion.powi(2)).sqrt(),
        ..p
    }
}

/// The margin against the TDI capability at `f`: `TDI(f) / nu_out(f)` (> 1 passes).
pub fn tdi_margin(lp: &TwoArmLoop, n: &MdalNoise, f: f64) -> f64 {
    Curve::tdi_capability([f, f]).at(f) / mdal_budget(lp, n, f).total
}

/// The MDAL pulling responses at `s`: `(Y_+, Y_-) = -G H_pm / (1 + L)` (eq. 25), or `None` if
/// the loop's sensor is not the modified dual.
pub fn pulling_responses(lp: &TwoArmLoop, s: Complex64) -> Option<(Complex64, Complex64)> {
    let AnySensor::Mdal(m) = lp.sensor() else {
        return None;
    };
    let (g, _, l) = lp.parts(s);
    let (hp, hm) = m.h(s);
    let d = 1.0 + l;
    Some((-g * hp / d, -g * hm / d))
}

/// Which Doppler-estimate error at lock acquisition: `nu_0` (step), `gamma_0 t` (ramp) or
/// `alpha_0 t^2 / 2` (parabola), each of unit size (Hz, Hz/s, Hz/s^2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Input {
    /// `1/s`.
    Step,
    /// `1/s^2`.
    Ramp,
    /// `1/s^3`.
    Parabola,
}

impl Input {
    fn order(self) -> i32 {
        match self {
            Input::Step => 1,
            Input::Ramp => 2,
            Input::Parabola => 3,
        }
    }
}

/// A sampled time response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeResponse {
    /// Times (s), from 0.
    pub t: Vec<f64>,
    /// Values.
    pub y: Vec<f64>,
}

impl TimeResponse {
    /// The largest `|y|` and when.
    pub fn peak(&self) -> (f64, f64) {
        self.t
            .iter()
            .zip(&self.y)
            .fold(
                (0.0, 0.0),
                |acc, (&t, &y)| if y.abs() > acc.1.abs() { (t, y) } else { acc },
            )
    }
}

/// `y(t)` for `0 <= t <= t_max` of the Laplace transform `h(s) * input(s)` (see the module
/// documentation for the method; `n_terms` is rounded up to a power of two).
pub fn time_response(
    h: impl Fn(Complex64) -> Complex64,
    input: Input,
    t_max: f64,
    n_terms: usize,
) -> TimeResponse {
    let n = n_terms.next_power_of_two().max(16);
    let big_t = 2.0 * t_max;
    let sigma = 18.4 / big_t;
    let m = 2 * n + 2;
    let f = |s: Complex64| h(s) / s.powi(input.order());
    let mut planner = RealFftPlanner::<f64>::new();
    let c2r = planner.plan_fft_inverse(m);
    let mut spec = c2r.make_input_vec();
    spec[0] = Complex64::new(f(Complex64::new(sigma, 0.0)).re / 2.0, 0.0);
    for (k, x) in spec.iter_mut().enumerate().take(n + 1).skip(1) {
        let s = Complex64::new(sigma, k as f64 * PI / big_t);
        let xk = PI * k as f64 / (n + 1) as f64;
        let lanczos = xk.sin() / xk;
        *x = f(s) * (lanczos / 2.0);
    }
    // Bin m/2 = n + 1 must be real for the inverse real FFT; it is left at 0 (truncated).
    spec[n + 1] = Complex64::new(0.0, 0.0);
    let mut out = c2r.make_output_vec();
    c2r.process(&mut spec, &mut out).expect("FFT sizes match");
    let dt = 2.0 * big_t / m as f64;
    let keep = ((t_max / dt).floor() as usize + 1).min(m);
    let t: Vec<f64> = (0..keep).map(|j| j as f64 * dt).collect();
    let y = t
        .iter()
        .zip(&out)
        .map(|(&t, &x)| (sigma * t).exp() / big_t * x)
        .collect();
    TimeResponse { t, y }
}

/// The refined worst margin of a locked-noise ASD against a curve over a band.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct BandMargin {
    /// The band (Hz).
    pub band_hz: [f64; 2],
    /// Where the margin is smallest (Hz).
    pub f: f64,
    /// `curve(f) / locked_noise(f)` there (>= 1 passes).
    pub margin: f64,
    /// The locked noise there (Hz/sqrt(Hz)).
    pub measured: f64,
    /// The curve there (Hz/sqrt(Hz)).
    pub limit: f64,
    /// Samples taken before every sampled local minimum was refined.
    pub samples: usize,
}

/// The analysis of a two-arm (or long single-arm) loop by the null-aware scan: what
/// `armlock analyze` writes as `summary.json` for such designs (and reads back from it, bit
/// for bit: serde_json's `float_roundtrip`). Made by `run::analyze::two_arm`, which judges
/// the requirements.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct TwoArmAnalysis {
    /// The design's name.
    pub design: String,
    /// Where it came from.
    pub origin: String,
    /// The sensor's name.
    pub sensor: String,
    /// One-way times of arm 13 and arm 12 (s).
    pub arms_one_way_s: [f64; 2],
    /// `tbar = tau_12 + tau_13` (s).
    pub tbar_s: f64,
    /// `2 dtau` (s).
    pub two_dtau_s: f64,
    /// The pure loop delay (s).
    pub loop_delay_s: f64,
    /// The open loop in words.
    pub description: String,
    /// Every crossing counted and summarised, the exact Nyquist verdict, amplification.
    pub scan: super::scan::ScanReport,
    /// The eq. 34 budget's margin against the TDI capability `(f, margin)` at 3 mHz and 1 Hz
    /// (LISA.md section 4's noise levels): point values.
    pub tdi_margins: Vec<(f64, f64)>,
    /// The refined worst TDI margin over the band of the design's `tdi-capability`
    /// requirement (LISA.md's 0.1 mHz - 1 Hz if it states none).
    pub tdi_worst: BandMargin,
    /// The design's requirements judged.
    pub requirements: Vec<crate::requirements::Verdict>,
    /// Scan settings used.
    pub settings: super::scan::ScanSettings,
    /// armlock version.
    pub version: String,
}

impl TwoArmAnalysis {
    /// The analysis of `sys`'s loop `lp` from its scan, with the judged `requirements` and
    /// the refined worst TDI margin.
    pub fn new(
        sys: &crate::system::System,
        lp: &TwoArmLoop,
        scan: super::scan::ScanReport,
        settings: &super::scan::ScanSettings,
        requirements: Vec<crate::requirements::Verdict>,
        tdi_worst: BandMargin,
    ) -> TwoArmAnalysis {
        let noise = MdalNoise::default();
        let tdi_margins = [3e-3, 1.0]
            .iter()
            .map(|&f| (f, tdi_margin(lp, &noise, f)))
            .collect();
        let a = lp.arms();
        TwoArmAnalysis {
            design: sys.design.name.clone(),
            origin: sys.design.origin.clone(),
            sensor: crate::sensor::Sensor::name(lp.sensor()).to_string(),
            arms_one_way_s: [a.tau_13, a.tau_12],
            tbar_s: a.tbar(),
            two_dtau_s: 2.0 * a.dtau(),
            loop_delay_s: lp.loop_delay(),
            description: "L = G * P_k * exp(-s tau_loop), exact arm delays".to_string(),
            scan,
            tdi_margins,
            tdi_worst,
            requirements,
            settings: settings.clone(),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }

    /// The terminal summary: the verdict first, then UGFs, crossings, the lowest margins
    /// (`verbose`: every one the scan kept, its `worst_k`), amplification, gains, TDI margins
    /// and the requirements.
    pub fn text(&self, verbose: bool) -> String {
        use std::fmt::Write;
        let s = &self.scan;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "design {} ({}): sensor {}, arms {:.6} s + {:.6} s one way (tbar {:.4} s, \
             2 dtau {:.4} s), loop delay {:.3e} s",
            self.design,
            self.origin,
            self.sensor,
            self.arms_one_way_s[0],
            self.arms_one_way_s[1],
            self.tbar_s,
            self.two_dtau_s,
            self.loop_delay_s
        );
        let _ = writeln!(
            o,
            "verdict: {} (Nyquist, exact through every null: {} clockwise encirclement(s) of -1)",
            if s.stable { "STABLE" } else { "UNSTABLE" },
            s.encirclements
        );
        let ugf = |c: &Option<super::scan::ScanCrossing>| {
            c.map_or("none".to_string(), |c| {
                format!("{:.6e} Hz (margin {:.1} deg)", c.f, c.phase_margin_deg)
            })
        };
        let _ = writeln!(
            o,
            "unity-gain crossings: {}; lower {}; upper {}",
            s.crossings,
            ugf(&s.lower_ugf),
            ugf(&s.upper_ugf)
        );
        let shown = if verbose {
            s.worst.len()
        } else {
            s.worst.len().min(5)
        };
        let _ = writeln!(
            o,
            "lowest phase margins ({shown} of the {} lowest the scan keeps, of {} crossings{}):",
            s.worst.len(),
            s.crossings,
            if verbose { "" } else { "; -v lists all kept" }
        );
        for c in s.worst.iter().take(shown) {
            let _ = writeln!(
                o,
                "  {:8.2} deg at {:.6e} Hz ({}, arg L {:+.2} deg)",
                c.phase_margin_deg,
                c.f,
                if c.rising { "rising" } else { "falling" },
                c.arg_l_deg
            );
        }
        let _ = writeln!(
            o,
            "by decade (f_lo: crossings, worst margin, max |1/(1+L)|):"
        );
        for b in s.bands.values().filter(|b| b.crossings > 0) {
            let w = b.worst.map_or(f64::NAN, |c| c.phase_margin_deg);
            let _ = writeln!(
                o,
                "  {:9.1e} Hz: {:7} crossings, {:7.2} deg, {:.3}",
                b.f_lo, b.crossings, w, b.max_amplification
            );
        }
        let _ = writeln!(
            o,
            "largest noise amplification |1/(1+L)|: {:.3} at {:.6e} Hz",
            s.max_amplification, s.max_amplification_f
        );
        for g in &s.named {
            let _ = writeln!(
                o,
                "at {} Hz: |L| = {:.6e}, |G| = {:.6e}, suppression {:.6e}",
                g.f, g.open_loop, g.controller, g.suppression
            );
        }
        for (f, m) in &self.tdi_margins {
            let _ = writeln!(o, "margin against TDI capability at {f} Hz: {m:.3}");
        }
        let w = &self.tdi_worst;
        let _ = writeln!(
            o,
            "worst margin against TDI capability over {:e}-{:e} Hz: {:.3} at {:.6e} Hz (refined)",
            w.band_hz[0], w.band_hz[1], w.margin, w.f
        );
        if !self.requirements.is_empty() {
            o.push_str(&crate::requirements::verdict_lines(&self.requirements));
        }
        o
    }
}
