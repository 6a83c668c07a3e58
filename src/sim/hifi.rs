//! The high-fidelity model (docs/model.md section 4), 100 kHz.
//!
//! Per sample (sign convention of docs/model.md section 2):
//! - light arriving at the repeater `in_r = nu_m(t - T) + D(t)`, at the master
//!   `in_m = nu_r(t - T) + D(t)`, with `T` the one-way delay in whole samples;
//! - `beat = local laser - incoming + shot`, `command = -G(beat or error)`,
//!   `laser = free-running noise + A(command)`;
//! - after lock the master error is `beat_m - hold`, `hold` the Doppler the beat held at
//!   the lock (`-(D(t_l) + D(t_l - T))`).
//!
//! Each loop closes through blocks with direct feed-through (`y = d u + f`), so each
//! sample's scalar loop equation is solved exactly: free responses first, then the laser
//! frequency, then every block is stepped with the solved inputs. No sample of delay is
//! inserted anywhere. The two loops are coupled only through the link delays, so within a
//! sample they are solved one after the other.
//!
//! Channels: `error` before the lock is the master beat note (nothing held yet, controller
//! not running), `command` is 0 then; `doppler` is the round-trip Doppler along the
//! light's path, `D(t) + D(t - T)` (with `D` zero before t = 0, like the empty link).

use super::block::Block;
use super::config::{stream, SimConfig};
use super::discrete_loop::{DiscreteLoop, Paths};
use super::registered::{AnalysisLoop, Registered};
use super::sink::{ch, grace_channels, ChannelSet, Frame, NCHAN};
use super::{Model, SimModel};
use crate::design::SimSettings;
use crate::filter::{DigitalFilter, DigitalFilterState, Method};
use crate::link::delay::DelayLine;
use crate::noise::{stream_rng, PowerLawNoise, PowerLawNoiseState as NoiseState};
use crate::system::System;
use crate::Result;
use num_complex::Complex64;
use std::f64::consts::PI;

/// The discretised high-fidelity model (immutable).
#[derive(Debug, Clone)]
pub struct Hifi {
    pub(crate) gm: Block,
    pub(crate) gr: Block,
    pub(crate) act: Block,
    pub(crate) delay: usize,
    pub(crate) fs: f64,
    laser: PowerLawNoise,
    shot: PowerLawNoise,
    on: super::Sources,
    /// Feed-throughs and the loop equations' inverse denominators.
    da: f64,
    dgm: f64,
    dgr: f64,
    inv_m: f64,
    inv_r: f64,
}

/// The mutable state of one high-fidelity run.
pub struct HifiState {
    gm: DigitalFilterState,
    gr: DigitalFilterState,
    am: DigitalFilterState,
    ar: DigitalFilterState,
    /// Master light on its way to the repeater, and back.
    to_repeater: DelayLine,
    to_master: DelayLine,
    /// The one-way Doppler `T` samples ago (for the round-trip channel and the hold).
    doppler: DelayLine,
    master_laser: NoiseState,
    repeater_laser: NoiseState,
    master_shot: NoiseState,
    repeater_shot: NoiseState,
}

impl Hifi {
    /// Discretises the filters of `cfg` at `cfg.sample_rate_hz`.
    pub fn new(cfg: &SimConfig) -> Result<Self> {
        // Plain bilinear: measured 1.7x (hifi) and 2.9x (econ) closer to the continuous loop
        // up to the upper UGF than prewarping every corner (notes/closing-sim.md).
        let gm = DigitalFilter::from_lti(&cfg.controller, cfg.sample_rate_hz, Method::Bilinear)?;
        // Plain bilinear: keeps the in-band gain of 2 pi 35e3 / s exactly (docs/model.md 4).
        let gr = DigitalFilter::from_lti(
            &cfg.repeater_controller,
            cfg.sample_rate_hz,
            Method::Bilinear,
        )?;
        let act = DigitalFilter::from_lti(&cfg.actuator, cfg.sample_rate_hz, Method::Bilinear)?;
        let (gm, gr, act) = (Block::new(gm), Block::new(gr), Block::new(act));
        let (da, dgm, dgr) = (act.d, gm.d, gr.d);
        Ok(Hifi {
            delay: cfg.delay_samples()?,
            fs: cfg.sample_rate_hz,
            laser: cfg.laser_noise.at_rate(cfg.sample_rate_hz)?,
            shot: cfg.shot_noise.at_rate(cfg.sample_rate_hz)?,
            on: cfg.sources,
            da,
            dgm,
            dgr,
            inv_m: 1.0 / (1.0 + da * dgm),
            inv_r: 1.0 / (1.0 + da * dgr),
            gm,
            gr,
            act,
        })
    }
}

/// A draw of `src` if the source is switched on, else 0 (the stream is then not advanced).
#[inline(always)]
pub(super) fn draw(on: bool, src: &PowerLawNoise, st: &mut NoiseState) -> f64 {
    if on {
        src.sample(st)
    } else {
        0.0
    }
}

impl SimModel<NCHAN> for Hifi {
    type State = HifiState;
    const CHANNELS: ChannelSet<NCHAN> = grace_channels(&[ch::MASTER, ch::REPEATER]);

    fn state(&self, seed: u64) -> HifiState {
        HifiState {
            gm: self.gm.state(),
            gr: self.gr.state(),
            am: self.act.state(),
            ar: self.act.state(),
            to_repeater: DelayLine::new(self.delay),
            to_master: DelayLine::new(self.delay),
            doppler: DelayLine::new(self.delay),
            master_laser: self.laser.state(stream_rng(seed, stream::MASTER_LASER)),
            repeater_laser: self.laser.state(stream_rng(seed, stream::REPEATER_LASER)),
            master_shot: self.shot.state(stream_rng(seed, stream::MASTER_SHOT)),
            repeater_shot: self.shot.state(stream_rng(seed, stream::REPEATER_SHOT)),
        }
    }

    fn beat_doppler(&self, st: &HifiState, d: f64) -> f64 {
        -(d + st.doppler.peek())
    }

    #[inline(always)]
    fn tick<const CLOSED: bool>(&self, st: &mut HifiState, d: f64, hold: f64) -> Frame {
        let da = self.da;
        let d_old = st.doppler.shift(d);
        let nfm = draw(self.on.master_laser, &self.laser, &mut st.master_laser);
        let nfr = draw(self.on.repeater_laser, &self.laser, &mut st.repeater_laser);
        let shm = draw(self.on.master_shot, &self.shot, &mut st.master_shot);
        let shr = draw(self.on.repeater_shot, &self.shot, &mut st.repeater_shot);

        // Repeater: nu_r = nfr + fa + da cmd, cmd = -(dgr beat + fg), beat = nu_r - in_r + shr.
        let in_r = st.to_repeater.peek() + d;
        // (free responses first; `apply` then adds the solved inputs: see `block`)
        let fa = self.act.free_step(&mut st.ar);
        let fg = self.gr.free_step(&mut st.gr);
        let nu_r = (nfr + fa - da * fg - da * self.dgr * (shr - in_r)) * self.inv_r;
        let beat_r = nu_r - in_r + shr;
        let cmd_r = -(self.dgr * beat_r + fg);
        self.gr.apply(&mut st.gr, beat_r);
        self.act.apply(&mut st.ar, cmd_r);
        let nu_r = nfr + fa + da * cmd_r;

        // Master, the same with err = beat - hold once locked.
        let in_m = st.to_master.peek() + d;
        let (nu_m, beat_m, err, cmd) = if CLOSED {
            let fa = self.act.free_step(&mut st.am);
            let fg = self.gm.free_step(&mut st.gm);
            let nu = (nfm + fa - da * fg - da * self.dgm * (shm - in_m - hold)) * self.inv_m;
            let beat = nu - in_m + shm;
            let err = beat - hold;
            let cmd = -(self.dgm * err + fg);
            self.gm.apply(&mut st.gm, err);
            self.act.apply(&mut st.am, cmd);
            (nfm + fa + da * cmd, beat, err, cmd)
        } else {
            let nu = nfm + self.act.free_step(&mut st.am);
            let beat = nu - in_m + shm;
            (nu, beat, beat, 0.0)
        };
        st.to_repeater.push(nu_m);
        st.to_master.push(nu_r);
        [nu_m, nfm, err, cmd, nu_r, beat_m, beat_r, d + d_old]
    }
}

impl DiscreteLoop for Hifi {
    /// `L = G_m A (1 - z^(-2T) R)`.
    fn open_loop(&self, f: f64) -> Complex64 {
        let z2t = Complex64::from_polar(1.0, -2.0 * PI * f * (2 * self.delay) as f64 / self.fs);
        self.gm.sys.response_hz(f)
            * self.act.sys.response_hz(f)
            * (1.0 - z2t * self.repeater_tracking(f))
    }

    fn paths(&self, f: f64) -> Paths {
        let cl = self.closed_loop(f);
        // nu_m (1 + L) = nfm - A G [shm - z^-T S nfr + z^-T R shr - (1 + z^-T R) D]
        let ag = self.act.sys.response_hz(f) * self.gm.sys.response_hz(f) * cl;
        let zt = Complex64::from_polar(1.0, -2.0 * PI * f * self.delay as f64 / self.fs);
        let lr = self.repeater_open_loop(f);
        let (r, s) = (lr / (1.0 + lr), 1.0 / (1.0 + lr));
        Paths {
            master_laser: cl,
            repeater_laser: ag * zt * s,
            master_shot: -ag,
            repeater_shot: -ag * zt * r,
            doppler_one_way: ag * (1.0 + zt * r),
        }
    }

    fn repeater_open_loop(&self, f: f64) -> Complex64 {
        self.act.sys.response_hz(f) * self.gr.sys.response_hz(f)
    }

    fn repeater_tracking(&self, f: f64) -> Complex64 {
        let l = self.repeater_open_loop(f);
        l / (1.0 + l)
    }

    /// Found by bisection of `|A G_r| = 1` between 1 Hz and Nyquist.
    fn repeater_crossing(&self) -> Option<(f64, f64)> {
        let g = |f: f64| self.repeater_open_loop(f).norm() - 1.0;
        let (mut lo, mut hi) = (1.0, 0.4999 * self.fs);
        if g(lo) < 0.0 || g(hi) > 0.0 {
            return None;
        }
        for _ in 0..100 {
            let mid = (lo * hi).sqrt();
            if g(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let l = self.repeater_open_loop(lo);
        Some((lo, 180.0 - l.arg().abs().to_degrees()))
    }
}

impl Registered for Hifi {
    const DEFAULT_DURATION_S: f64 = 10.0;
    const ANALYSIS: AnalysisLoop = AnalysisLoop::Delayed;

    fn sample_rate_hz(sim: &SimSettings) -> f64 {
        sim.hifi_rate_hz
    }

    /// Every sample for a run of up to 10 s (the paper's fast runs), else 10 Hz.
    fn auto_save_rate_hz(duration_s: f64) -> Option<f64> {
        if duration_s <= 10.0 {
            None
        } else {
            Some(10.0)
        }
    }

    /// The high-fidelity model of a two-arm design (two arms or a `[sensor]`) is the
    /// two-arm model.
    fn runs_as(asked: Model, sys: &System) -> Result<Model> {
        Ok(if sys.is_two_arm() {
            Model::TwoArm
        } else {
            asked
        })
    }

    fn validate(cfg: &SimConfig) -> Result<()> {
        cfg.delay_samples().map(|_| ())
    }

    /// Exact delay `exp(-s tau)`, continuous controller, actuator and repeater loop.
    fn continuous_open_loop(cfg: &SimConfig, f: f64) -> Complex64 {
        let a = cfg.actuator.eval_hz(f);
        let lr = a * cfg.repeater_controller.eval_hz(f);
        let r = lr / (1.0 + lr);
        let delay = Complex64::from_polar(1.0, -2.0 * PI * f * cfg.tau_s);
        cfg.controller.eval_hz(f) * a * (1.0 - delay * r)
    }
}
