//! The economized model (docs/model.md section 4), 4 kHz.
//!
//! `beat = T_econ(nu_m) - 2 D(t) + shot` (the incoming light carries the round-trip Doppler
//! and the beat is local minus incoming, as in the high-fidelity model), `nu_m = free +
//! command` (no actuator), `command = -G_econ(error)` with `G_econ` the controller without
//! stage 3; after lock `error = beat - hold`, `hold = -2 D(t_l)`. The loop through the
//! feed-throughs of `T_econ` and `G_econ` is solved exactly each sample.
//!
//! Channels: `repeater` and `beat_repeater` have no meaning here: NaN in the frames and
//! not saved ([`SimModel::ABSENT`]);
//! `doppler` is the round-trip Doppler `2 D(t)`; `error` before the lock is the beat note.

use super::block::Block;
use super::config::{stream, SimConfig};
use super::discrete_loop::{DiscreteLoop, Paths};
use super::registered::{AnalysisLoop, Registered};
use super::sink::{ch, grace_channels, ChannelSet, Frame, NCHAN};
use super::{Model, SimModel};
use crate::design::SimSettings;
use crate::filter::{DigitalFilter, DigitalFilterState, Method, Process};
use crate::noise::{stream_rng, PowerLawNoise, PowerLawNoiseState as NoiseState};
use crate::system::System;
use crate::{Error, Result};
use num_complex::Complex64;

/// The discretised economized model (immutable).
#[derive(Debug, Clone)]
pub struct Econ {
    pub(crate) gm: Block,
    pub(crate) arm: Block,
    laser: PowerLawNoise,
    shot: PowerLawNoise,
    on: super::Sources,
    dg: f64,
    /// Coefficients of the loop solved for `err` and `nu` (see `tick`).
    inv: f64,
    kappa: f64,
    ce: f64,
    inv_dg: f64,
}

/// The mutable state of one economized run.
pub struct EconState {
    gm: DigitalFilterState,
    arm: DigitalFilterState,
    master_laser: NoiseState,
    master_shot: NoiseState,
}

impl Econ {
    /// Discretises the filters of `cfg` at `cfg.sample_rate_hz`.
    pub fn new(cfg: &SimConfig) -> Result<Self> {
        // Plain bilinear: measured 1.7x (hifi) and 2.9x (econ) closer to the continuous loop
        // up to the upper UGF than prewarping every corner (notes/closing-sim.md).
        let gm = DigitalFilter::from_lti(&cfg.controller, cfg.sample_rate_hz, Method::Bilinear)?;
        let arm = DigitalFilter::from_lti(&cfg.arm, cfg.sample_rate_hz, Method::Bilinear)?;
        let (gm, arm) = (Block::new(gm), Block::new(arm));
        let (dg, dt) = (gm.d, arm.d);
        let inv = 1.0 / (1.0 + dg * dt);
        let kappa = dt * inv;
        Ok(Econ {
            laser: cfg.laser_noise.at_rate(cfg.sample_rate_hz)?,
            shot: cfg.shot_noise.at_rate(cfg.sample_rate_hz)?,
            on: cfg.sources,
            dg,
            inv,
            kappa,
            ce: 1.0 - kappa * dg,
            inv_dg: inv * dg,
            gm,
            arm,
        })
    }
}

impl SimModel<NCHAN> for Econ {
    type State = EconState;
    // The frame keeps the GRACE-FO width (one sink type for both models); the repeater
    // channels it lacks are declared absent, so run files leave them out.
    const CHANNELS: ChannelSet<NCHAN> = grace_channels(&[ch::MASTER]);
    const ABSENT: &'static [usize] = &[ch::REPEATER, ch::BEAT_REPEATER];

    fn state(&self, seed: u64) -> EconState {
        EconState {
            gm: self.gm.state(),
            arm: self.arm.state(),
            master_laser: self.laser.state(stream_rng(seed, stream::MASTER_LASER)),
            master_shot: self.shot.state(stream_rng(seed, stream::MASTER_SHOT)),
        }
    }

    fn beat_doppler(&self, _st: &EconState, d: f64) -> f64 {
        -2.0 * d
    }

    #[inline(always)]
    fn tick<const CLOSED: bool>(&self, st: &mut EconState, d: f64, hold: f64) -> Frame {
        let rt = 2.0 * d;
        let nfm = if self.on.master_laser {
            self.laser.sample(&mut st.master_laser)
        } else {
            0.0
        };
        let shm = if self.on.master_shot {
            self.shot.sample(&mut st.master_shot)
        } else {
            0.0
        };
        if CLOSED {
            // The loop nu = nfm - fg - dg err, err = dt nu + ft + v (v = shm - rt - hold),
            // solved for both unknowns as direct functions of the free responses, so that
            // neither waits for the other (no speed change measured: the loop is not bound
            // by this chain) and every channel is computed once.
            let ft = self.arm.free_step(&mut st.arm);
            let fg = self.gm.free_step(&mut st.gm);
            let v = shm - rt - hold;
            let we = self.kappa * nfm + self.ce * v;
            let wn = self.inv * (nfm - self.dg * v);
            let err = (self.ce * ft + we) - self.kappa * fg;
            let nu = (wn - self.inv_dg * ft) - self.inv * fg;
            self.gm.apply(&mut st.gm, err);
            self.arm.apply(&mut st.arm, nu);
            let cmd = nu - nfm;
            [nu, nfm, err, cmd, f64::NAN, err + hold, f64::NAN, rt]
        } else {
            let beat = self.arm.sys.process(&mut st.arm, nfm) - rt + shm;
            [nfm, nfm, beat, 0.0, f64::NAN, beat, f64::NAN, rt]
        }
    }
}

impl DiscreteLoop for Econ {
    /// `L = G_econ T_econ`.
    fn open_loop(&self, f: f64) -> Complex64 {
        self.gm.sys.response_hz(f) * self.arm.sys.response_hz(f)
    }

    fn paths(&self, f: f64) -> Paths {
        // nu (1 + L) = nfm - G (shm - 2 D)
        let cl = self.closed_loop(f);
        let g = self.gm.sys.response_hz(f) * cl;
        Paths {
            master_laser: cl,
            repeater_laser: Complex64::new(0.0, 0.0),
            master_shot: -g,
            repeater_shot: Complex64::new(0.0, 0.0),
            doppler_one_way: 2.0 * g,
        }
    }
}

impl Registered for Econ {
    const DEFAULT_DURATION_S: f64 = 10_000.0;
    const ANALYSIS: AnalysisLoop = AnalysisLoop::Economized;

    fn sample_rate_hz(sim: &SimSettings) -> f64 {
        sim.econ_rate_hz
    }

    /// A two-arm design has no economized model: an error at its `sensor`.
    fn runs_as(asked: Model, sys: &System) -> Result<Model> {
        if sys.is_two_arm() {
            return Err(Error::input(
                format!("{}: sensor", sys.design.origin),
                "the econ model simulates one arm with its single-arm sensor; this design has \
                 two arms or a [sensor] section: use the two-arm model (--model two-arm)",
            ));
        }
        Ok(asked)
    }

    /// The economized controller (the design's `economized_controller`: an error without).
    fn configure(sys: &System, cfg: &mut SimConfig) -> Result<()> {
        cfg.controller = sys.econ_controller()?;
        Ok(())
    }

    /// `G T_econ`.
    fn continuous_open_loop(cfg: &SimConfig, f: f64) -> Complex64 {
        cfg.controller.eval_hz(f) * cfg.arm.eval_hz(f)
    }
}
