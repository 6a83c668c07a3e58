//! The LISA two-arm high-fidelity model (docs/lisa-sim.md; LISA.md sections 1-4), 100 kHz.
//!
//! Per sample `n` (frequency units, sign convention of docs/model.md section 2):
//! - master laser `nu[n] = free-running[n] + c(n - D)`, `c` the command and `D >= 1` the
//!   loop delay in samples (actuator + phasemeter + transponder, in series with the loop as
//!   in the frequency-domain `TwoArmLoop`), read by a first-order (linear) Lagrange stage
//!   between `c[n - k]` and `c[n - k - 1]`, `k = floor(D)`;
//! - two ideal transponders return the incoming light; the light back at the master is the
//!   laser delayed by each arm's round trip `2 tau_1j` (order-31 Lagrange, weights cached:
//!   the arms are constant over a run) plus that arm's round-trip Doppler `D_1j(t)`;
//! - beat notes `phi_1j = nu - nu(t - 2 tau_1j) - D_1j + shot_master_1j - shot_far_j` (the
//!   far phasemeter's noise rides back on the returned light; being independent white-phase
//!   noise, its delay does not change its statistics and is not modelled). The two are
//!   independent Gaussian sequences of one spectrum, so their difference is drawn as one
//!   sequence of that spectrum times `sqrt(ends)` (`ends` the phasemeters switched on): the
//!   same statistics for one draw per arm instead of two;
//! - once locked, the held Doppler `D_1j(t_lock)` is added back to each beat; the sensor is
//!   `H_+(phi_13 + phi_12) - H_-(phi_13 - phi_12)` (so the mapping is `[H_+ - H_-, H_+ + H_-]`,
//!   the signs of [`crate::sensor::Mdal`]), the command `c = -G(sensor)`.
//!
//! With `D >= 1` sample nothing in the loop feeds through within a sample, so each sample is
//! explicit: laser, beats, sensor, command. Clock noise (through the heterodyne frequency)
//! and spacecraft motion are not modelled.
//!
//! What the loop does not change (the noises, each arm's Doppler and, the arms being longer
//! than a block, the arm reads) is made 128 samples ahead; the normals come four lanes at a
//! time from [`crate::noise::Gauss4`], one per source stream (docs/lisa-sim.md,
//! "Throughput").
//!
//! Channels: `laser`, `laser_free`, `sensor` and `command` (both 0 before the lock: the
//! sensor filters start at the lock), `beat_13`, `beat_12`, `doppler_13`, `doppler_12`.

use super::config::{stream, SimConfig};
use super::discrete_loop::{DiscreteLoop, Paths};
use super::sink::{ChannelSet, Frame, NCHAN};
pub use super::two_arm_input::{
    arm_doppler, read_csv, ArmDopplerInput, TwoArmSpec, MAX_ROUND_TRIP_SAMPLES,
};
use super::SimModel;
use crate::filter::{DigitalFilter, DigitalFilterState, Lagrange, LagrangeDelay, Method, Tap};
use crate::lti::Lti;
use crate::noise::{stream_rng, PowerLawBlockState as NoiseState, PowerLawNoise};
use crate::sensor::{AnySensor, TwoArmLoop};
use crate::{Error, Result};
use num_complex::Complex64;
use std::f64::consts::PI;

/// The Lagrange order of the arm delays (as LISA's simulators use).
pub const ARM_LAGRANGE_ORDER: usize = 31;

/// Noise streams of the phasemeters beyond the GRACE-FO ones (see [`stream`]): the sensing
/// noise of arm 13 (both its phasemeters) is `MASTER_SHOT`, arm 12's `SHOT_12`.
pub mod arm_stream {
    /// The sensing noise of arm 12 (both its phasemeters).
    pub const SHOT_12: u64 = 4;
}

/// Index of each two-arm channel in a frame.
pub mod ch2 {
    pub const LASER: usize = 0;
    pub const LASER_FREE: usize = 1;
    pub const SENSOR: usize = 2;
    pub const COMMAND: usize = 3;
    pub const BEAT_13: usize = 4;
    pub const BEAT_12: usize = 5;
    pub const DOPPLER_13: usize = 6;
    pub const DOPPLER_12: usize = 7;
}

/// The two-arm model's channels (all in Hz).
pub const TWO_ARM_CHANNELS: ChannelSet<NCHAN> = ChannelSet {
    names: [
        "laser",
        "laser_free",
        "sensor",
        "command",
        "beat_13",
        "beat_12",
        "doppler_13",
        "doppler_12",
    ],
    units: ["Hz"; NCHAN],
    guarded: &[ch2::LASER],
};

/// The sensor's two filters `(H_+, H_-)` on the sum and the difference of the beats:
/// single `(1/2, -1/2)`, common `(1, 0)`, difference `(0, -1)`, dual `(1, E/(s dtau))`,
/// modified dual `(F_C + F_D, E F_D/(s dtau))` (one of `F_D`'s zeros at 0 cancels the `1/s`
/// exactly, so no integrator meets a differentiator in the discrete filter).
pub fn sensor_filters(sensor: &AnySensor) -> (Lti, Lti) {
    let over_s = |k: f64| Lti::Zpk {
        k,
        zeros: vec![],
        poles: vec![Complex64::new(0.0, 0.0)],
    };
    match sensor {
        AnySensor::Single(_) => (Lti::gain(0.5), Lti::gain(-0.5)),
        AnySensor::Common(_) => (Lti::gain(1.0), Lti::gain(0.0)),
        AnySensor::Difference(_) => (Lti::gain(0.0), Lti::gain(-1.0)),
        AnySensor::Dual(d) => (
            Lti::gain(1.0),
            Lti::Product(vec![d.e().clone(), over_s(1.0 / d.dtau())]),
        ),
        AnySensor::Mdal(m) => {
            let hp = Lti::Sum(vec![m.fc().clone(), m.fd().clone()]);
            let fd_over_s = match m.fd() {
                Lti::Zpk { k, zeros, poles } if zeros.iter().any(|z| z.norm() == 0.0) => {
                    let mut zeros = zeros.clone();
                    let i = zeros.iter().position(|z| z.norm() == 0.0).unwrap_or(0);
                    zeros.remove(i);
                    Lti::Zpk {
                        k: k / m.dtau(),
                        zeros,
                        poles: poles.clone(),
                    }
                }
                other => Lti::Product(vec![other.clone(), over_s(1.0 / m.dtau())]),
            };
            (hp, Lti::Product(vec![m.e().clone(), fd_over_s]))
        }
    }
}

/// The discretised two-arm model (immutable).
#[derive(Debug, Clone)]
pub struct TwoArm {
    pub(crate) g: DigitalFilter,
    pub(crate) hp: DigitalFilter,
    pub(crate) hm: DigitalFilter,
    pub(crate) fs: f64,
    /// Round trips in samples (arm 13, arm 12).
    pub(crate) round_trip: [f64; 2],
    /// Loop delay `k + a` samples: `c(n - D) = (1 - a) c[n - k] + a c[n - k - 1]`.
    pub(crate) delay_int: usize,
    pub(crate) delay_frac: f64,
    cmd_mask: usize,
    lagrange: Lagrange,
    laser: PowerLawNoise,
    /// One phasemeter's noise (for the prediction).
    shot: PowerLawNoise,
    /// An arm's sensing noise: the phasemeters switched on, `sqrt(ends)` times `shot`.
    arm_shot: PowerLawNoise,
    on: super::Sources,
    doppler: [ArmDopplerInput; 2],
    /// The continuous loop (exact delays), for the comparison.
    pub(crate) continuous: TwoArmLoop,
}

/// The mutable state of one two-arm run.
pub struct TwoArmState {
    g: DigitalFilterState,
    hp: DigitalFilterState,
    hm: DigitalFilterState,
    /// The master light on its round trips (both arms carry the same laser: one line).
    line: LagrangeDelay,
    /// Where arm 13 and arm 12 read it (their round trips).
    arm: [Tap; 2],
    /// Past commands (ring, power-of-two length).
    cmd: Vec<f64>,
    n: u64,
    /// The beat notes' Doppler held at the lock (`None` before it).
    hold: Option<[f64; 2]>,
    laser: NoiseState,
    /// Each arm's sensing noise (master minus far phasemeter).
    shot: [NoiseState; 2],
    /// The inputs of the next samples, made a block at a time.
    ahead: Box<Ahead>,
}

/// How many samples' inputs [`Ahead`] holds (a power of two; its 7 arrays, 7 kB, stay in L1).
const AHEAD: usize = 128;

/// Everything a sample takes that the loop does not change, made [`AHEAD`] samples at a
/// time (each noise from its own stream, four lanes wide; the Doppler; the arm reads eight at
/// a time four lanes wide, [`LagrangeDelay::read_tap_ahead`], the same sums as one read
/// after each push, bit for bit), so the per-sample loop is the feedback path alone.
struct Ahead {
    /// Next entry, and how many are filled.
    at: usize,
    len: usize,
    /// How far ahead the arm reads can be made (`0`: the shortest arm needs the sample
    /// just pushed, and is read after the push).
    reads_ahead: usize,
    laser: [f64; AHEAD],
    doppler: [[f64; AHEAD]; 2],
    /// The arm reads (scratch for `rest`).
    read: [[f64; AHEAD]; 2],
    /// `shot - read - Doppler` of each arm (`shot - Doppler` when read after the push).
    rest: [[f64; AHEAD]; 2],
}

impl TwoArm {
    /// Discretises the controller and sensor filters of `cfg` (bilinear, as the GRACE-FO
    /// models) and sizes the delays. An error if `cfg` has no two-arm spec.
    pub fn new(cfg: &SimConfig) -> Result<Self> {
        let spec = cfg.two_arm.as_ref().ok_or_else(|| {
            Error::input(
                "simulation: two_arm",
                "the two-arm model needs the two-arm part of the configuration",
            )
        })?;
        let (hp, hm) = sensor_filters(&spec.sensor);
        let bil = |l: &Lti| DigitalFilter::from_lti(l, cfg.sample_rate_hz, Method::Bilinear);
        let d = spec.loop_delay_samples(cfg.sample_rate_hz);
        let delay_int = d.floor() as usize;
        let cmd_len = (delay_int + 2).next_power_of_two();
        let lagrange = Lagrange::new(ARM_LAGRANGE_ORDER)?;
        let a = &spec.arms;
        Ok(TwoArm {
            g: bil(&cfg.controller)?,
            hp: bil(&hp)?,
            hm: bil(&hm)?,
            fs: cfg.sample_rate_hz,
            round_trip: [
                2.0 * a.tau_13 * cfg.sample_rate_hz,
                2.0 * a.tau_12 * cfg.sample_rate_hz,
            ],
            delay_int,
            delay_frac: d - d.floor(),
            cmd_mask: cmd_len - 1,
            lagrange,
            laser: cfg.laser_noise.at_rate(cfg.sample_rate_hz)?,
            shot: cfg.shot_noise.at_rate(cfg.sample_rate_hz)?,
            arm_shot: PowerLawNoise::new(
                cfg.shot_noise.asd_at_1hz * phasemeters_on(cfg.sources).sqrt(),
                cfg.shot_noise.exponent,
                cfg.sample_rate_hz,
            )?,
            on: cfg.sources,
            doppler: spec.doppler.clone(),
            continuous: TwoArmLoop::new(
                cfg.controller.clone(),
                spec.sensor.clone(),
                spec.arms,
                spec.loop_delay_s,
            )?,
        })
    }

    /// The discrete open loop `L(f) = G(z) [H_+(z)(P_13 + P_12) - H_-(z)(P_13 - P_12)] Z_D`
    /// exactly as the model realises it: `P_1j = 1 - Lagrange FIR of the round trip`,
    /// `Z_D = z^-k (1 - a + a z^-1)`.
    pub fn open_loop(&self, f: f64) -> Complex64 {
        let (g, [a, b], zd) = self.parts(f);
        let (p13, p12) = (self.arm_response(0, f), self.arm_response(1, f));
        g * (a * p13 + b * p12) * zd
    }

    /// `(G, [a, b], Z_D)` at `f`: the discrete controller, the sensor's mapping
    /// `[H_+ - H_-, H_+ + H_-]` and the loop delay.
    pub fn parts(&self, f: f64) -> (Complex64, [Complex64; 2], Complex64) {
        let (hp, hm) = (self.hp.response_hz(f), self.hm.response_hz(f));
        let w = 2.0 * PI * f / self.fs;
        let zk = Complex64::from_polar(1.0, -w * self.delay_int as f64);
        let zd = zk * ((1.0 - self.delay_frac) + self.delay_frac * Complex64::from_polar(1.0, -w));
        (self.g.response_hz(f), [hp - hm, hp + hm], zd)
    }

    /// `1 - (the Lagrange FIR of arm j's round trip)` at `f`, from the weights the delay line
    /// uses (the read position splits as in [`LagrangeDelay::set_delay`]).
    pub fn arm_response(&self, j: usize, f: f64) -> Complex64 {
        let d = self.round_trip[j];
        let fl = d.floor();
        let (int, mu) = if fl == d {
            (d as usize, 0.0)
        } else {
            (fl as usize + 1, 1.0 - (d - fl))
        };
        let n = self.lagrange.order() + 1;
        let h = self.lagrange.half();
        let mut wts = [0.0; 64];
        self.lagrange.weights(mu, &mut wts);
        let w = 2.0 * PI * f / self.fs;
        let mut acc = Complex64::new(0.0, 0.0);
        for (k, wk) in wts[..n].iter().enumerate() {
            // Point k is (int + h - 1 - k) samples before the newest.
            acc += *wk * Complex64::from_polar(1.0, -w * (int + h - 1) as f64 + w * k as f64);
        }
        1.0 - acc
    }

    /// The locked laser's ASD (Hz/sqrt(Hz)) predicted at `f` from the discrete loop and the
    /// generated noises: `|1/(1+L)|^2 S_laser + |G Z_D/(1+L)|^2 (|a|^2 + |b|^2) 2 S_shot`
    /// (two phasemeters per arm, every source as switched on).
    pub fn predicted_asd(&self, f: f64) -> f64 {
        let (g, [a, b], zd) = self.parts(f);
        let cl = 1.0 / (1.0 + self.open_loop(f));
        let laser = if self.on.master_laser {
            self.laser.discrete_asd_hz(f).powi(2)
        } else {
            0.0
        };
        let ends = phasemeters_on(self.on);
        let shot = (g * zd * cl).norm_sqr()
            * (a.norm_sqr() + b.norm_sqr())
            * ends
            * self.shot.discrete_asd_hz(f).powi(2);
        (cl.norm_sqr() * laser + shot).sqrt()
    }

    /// The continuous loop `G P_k exp(-s tau_loop)` of the same configuration.
    pub fn continuous_loop(&self) -> &TwoArmLoop {
        &self.continuous
    }

    /// The loop delay realised (samples, `>= 1`).
    pub fn loop_delay_samples(&self) -> f64 {
        self.delay_int as f64 + self.delay_frac
    }

    /// Makes the next block of [`Ahead`] from sample `st.n - 1` on (called before that
    /// sample's push, so the line holds everything the block's reads need).
    #[inline(never)]
    fn refill(&self, st: &mut TwoArmState) {
        let n0 = st.n - 1;
        let a = &mut *st.ahead;
        let len = if a.reads_ahead > 0 {
            AHEAD.min(a.reads_ahead)
        } else {
            AHEAD
        };
        let on = self.on;
        let fill = |on: bool, src: &PowerLawNoise, s: &mut NoiseState, out: &mut [f64]| {
            if on {
                src.fill_block(s, out);
            } else {
                out.fill(0.0);
            }
        };
        fill(
            on.master_laser,
            &self.laser,
            &mut st.laser,
            &mut a.laser[..len],
        );
        // The sensing noise straight into `rest`, which the reads and Doppler then join.
        let sensing = on.master_shot || on.repeater_shot;
        for (out, s) in a.rest.iter_mut().zip(&mut st.shot) {
            fill(sensing, &self.arm_shot, s, &mut out[..len]);
        }
        for (j, d) in self.doppler.iter().enumerate() {
            let out = &mut a.doppler[j][..len];
            match d {
                // (a constant or no Doppler: no clock to evaluate)
                ArmDopplerInput::Poly(c) if c.len() <= 1 => out.fill(d.at(0.0)),
                _ => {
                    for (k, x) in out.iter_mut().enumerate() {
                        *x = d.at((n0 + k as u64) as f64 / self.fs);
                    }
                }
            }
        }
        for j in 0..2 {
            let (rest, dop) = (&mut a.rest[j][..len], &a.doppler[j][..len]);
            if a.reads_ahead > 0 {
                let read = &mut a.read[j][..len];
                st.line.read_tap_ahead(&st.arm[j], read);
                for ((r, x), d) in rest.iter_mut().zip(&*read).zip(dop) {
                    *r = (*r - x) - d;
                }
            } else {
                for (r, d) in rest.iter_mut().zip(dop) {
                    *r -= d;
                }
            }
        }
        a.at = 0;
        a.len = len;
    }

    #[inline(always)]
    fn doppler_at(&self, n: u64) -> [f64; 2] {
        let t = n as f64 / self.fs;
        [self.doppler[0].at(t), self.doppler[1].at(t)]
    }
}

/// How many of an arm's two phasemeters (the master's, the far one's) are switched on.
fn phasemeters_on(on: super::Sources) -> f64 {
    on.master_shot as u8 as f64 + on.repeater_shot as u8 as f64
}

impl SimModel<NCHAN> for TwoArm {
    type State = TwoArmState;
    const CHANNELS: ChannelSet<NCHAN> = TWO_ARM_CHANNELS;
    // Each arm's Doppler is the model's own (`TwoArmSpec::doppler`).
    const SINGLE_ARM_DOPPLER: bool = false;
    // Its loop is mostly filter arithmetic: under AVX2 callgrind counted 1085 -> 1018
    // instructions per sample (when its arm reads were still made in the loop).
    const AVX2_LOOP: bool = true;

    fn state(&self, seed: u64) -> TwoArmState {
        let [d13, d12] = self.round_trip;
        let line = LagrangeDelay::new(self.lagrange.clone(), d13.max(d12) + 1.0)
            .expect("round trips were validated to exceed the interpolator's half width");
        let rng = |k| stream_rng(seed, k);
        let arm = [line.tap(d13), line.tap(d12)];
        let reads_ahead = line.ahead(&arm[0]).min(line.ahead(&arm[1]));
        TwoArmState {
            g: self.g.state(),
            hp: self.hp.state(),
            hm: self.hm.state(),
            arm,
            line,
            cmd: vec![0.0; self.cmd_mask + 1],
            n: 0,
            hold: None,
            laser: self.laser.block_state(rng(stream::MASTER_LASER)),
            shot: [
                self.arm_shot.block_state(rng(stream::MASTER_SHOT)),
                self.arm_shot.block_state(rng(arm_stream::SHOT_12)),
            ],
            ahead: Box::new(Ahead {
                at: 0,
                len: 0,
                reads_ahead,
                laser: [0.0; AHEAD],
                doppler: [[0.0; AHEAD]; 2],
                read: [[0.0; AHEAD]; 2],
                rest: [[0.0; AHEAD]; 2],
            }),
        }
    }

    /// Not used by this model (it holds each arm's Doppler itself at its first closed
    /// sample); returns arm 13's beat Doppler for the record.
    fn beat_doppler(&self, st: &TwoArmState, _d: f64) -> f64 {
        -self.doppler_at(st.n)[0]
    }

    #[inline(always)]
    fn tick<const CLOSED: bool>(&self, st: &mut TwoArmState, _d: f64, _hold: f64) -> Frame {
        let n = st.n;
        st.n += 1;
        if st.ahead.at == st.ahead.len {
            self.refill(st);
        }
        let a = &mut *st.ahead;
        let i = a.at & (AHEAD - 1);
        a.at += 1;
        let (nf, d13, d12) = (a.laser[i], a.doppler[0][i], a.doppler[1][i]);
        // c(n - D) from c[n - k] and c[n - k - 1] (k >= 1: both already computed).
        let m = self.cmd_mask;
        let ni = n as usize;
        let c_k = st.cmd[ni.wrapping_sub(self.delay_int) & m];
        let c_k1 = st.cmd[ni.wrapping_sub(self.delay_int + 1) & m];
        let nu = nf + ((1.0 - self.delay_frac) * c_k + self.delay_frac * c_k1);
        st.line.push(nu);
        // beat_1j = nu + p_1j, p_1j = shot - read - Doppler made ahead (or, for an arm so
        // short that it reads the sample just pushed, the read taken now).
        let (p13, p12) = if a.reads_ahead > 0 {
            (a.rest[0][i], a.rest[1][i])
        } else {
            (
                a.rest[0][i] - st.line.read_tap(&st.arm[0]),
                a.rest[1][i] - st.line.read_tap(&st.arm[1]),
            )
        };
        let (beat13, beat12) = (nu + p13, nu + p12);
        let (sensor, cmd) = if CLOSED {
            let h = match st.hold {
                Some(h) => h,
                None => *st.hold.insert([d13, d12]),
            };
            // e_1j = beat_1j + held Doppler = nu + q_1j. The sum's part known before nu
            // is added once, and the common laser cancels exactly from the difference, so
            // only `2 nu + q` waits on the feedback (and no rounding of nu enters e13 - e12).
            let (q13, q12) = (p13 + h[0], p12 + h[1]);
            // (inlined, first-order updates fused: this loop is compiled for AVX2 and FMA,
            // see `AVX2_LOOP`; elsewhere `mul_add` gives the same bits, slower)
            let s = self.hp.step_inline_fma(&mut st.hp, 2.0 * nu + (q13 + q12))
                - self.hm.step_inline_fma(&mut st.hm, q13 - q12);
            (s, -self.g.step_inline_fma(&mut st.g, s))
        } else {
            (0.0, 0.0)
        };
        st.cmd[ni & m] = cmd;
        [nu, nf, sensor, cmd, beat13, beat12, d13, d12]
    }
}

impl DiscreteLoop for TwoArm {
    fn open_loop(&self, f: f64) -> Complex64 {
        TwoArm::open_loop(self, f)
    }

    fn paths(&self, f: f64) -> Paths {
        // nu (1 + L) = nf - G Z_D (a n_13 + b n_12), n_1j the sensing noise of arm
        // 1j (master phasemeter minus far one) or minus its Doppler error.
        let cl = self.closed_loop(f);
        let (g, [a, b], zd) = self.parts(f);
        let gz = g * zd * cl;
        Paths {
            master_laser: cl,
            repeater_laser: Complex64::new(0.0, 0.0),
            master_shot: -gz * a,
            repeater_shot: -gz * b,
            doppler_one_way: gz * a,
        }
    }
}
