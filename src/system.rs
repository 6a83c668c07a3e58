//! One description of the physical system, built once from a [`Design`] and read by both the
//! frequency-domain analysis ([`crate::response`]) and the simulators ([`crate::sim`]).
//!
//! A [`System`] holds the continuous transfer functions (master and economized controllers,
//! the arm(s) with their round-trip times and economized models, the repeater's controller,
//! the actuator, any pure loop delay), the noise sources and the simulation settings. The
//! analysis asks it for its loops ([`System::delayed_loop`], [`System::econ_loop`]) and budget
//! inputs ([`System::budget_inputs`]); a simulation is configured from it
//! ([`System::sim_config`]). The builders below are the only place each transfer function of
//! a design is written.
//!
//! ```
//! use armlock::design::Design;
//! use armlock::system::System;
//! use armlock::sim::Model;
//! let sys = System::from_design(&Design::load("grace-fo").unwrap()).unwrap();
//! let lp = sys.delayed_loop();
//! // The arm T = 1 - exp(-s tau) has a null at 1/tau: there L = 0 and 1/(1+L) = 1.
//! let tau = sys.arms[0].round_trip_s;
//! assert!(lp.open_loop(1.0 / tau).norm() < 1e-6 * sys.controller.eval_hz(1.0 / tau).norm());
//! let cfg = sys.sim_config(Model::Econ, 1.0, 7).unwrap();
//! assert_eq!(cfg.sample_rate_hz, sys.sample_rate_hz(Model::Econ));
//! ```

use crate::design::{Design, EconArm, Noise, SimSettings};
use crate::lti::Lti;
use crate::noise::{laser::Laser, shot::Shot};
use crate::response::budget::BudgetInputs;
use crate::response::{frequency_grid, nyquist, GridSettings, Loop};
use crate::sensor::{AnySensor, Arms, Dual, Mdal, Single, TwoArmLoop};
use crate::sim::{AnalysisLoop, DopplerInput, Model, SimConfig, Sources};
use crate::{Error, Result};
use num_complex::Complex64;
use std::f64::consts::PI;

/// One arm: a round trip of light between the master and a far spacecraft whose laser is
/// phase-locked to the incoming light (the repeater).
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    /// A short name (`"arm"` for a single-arm design).
    pub name: String,
    /// Round-trip light time (s); one way is half of it.
    pub round_trip_s: f64,
    /// The economized model of the round trip, `T_econ(s)` (docs/model.md section 4).
    pub economized: Lti,
}

/// The physical system of a design, with every transfer function built once.
///
/// The fields are built from `design`; to change a parameter, change the design and build
/// the system again (the budget reads the repeater's and actuator's numbers from `design`,
/// in the closed forms of [`crate::response::budget`]).
#[derive(Debug, Clone)]
pub struct System {
    /// The design it was built from (names, origin, the parameters behind each field).
    pub design: Design,
    /// The master controller `G_m` (high-fidelity model and the delayed loop).
    pub controller: Lti,
    /// The economized model's controller, if the design states one.
    pub economized_controller: Option<Lti>,
    /// The arms (one for GRACE-FO; for two, arm 13 then arm 12). The single-arm loops use the
    /// first; the two-arm loop ([`System::two_arm_loop`]) combines them through `sensor`.
    pub arms: Vec<Arm>,
    /// The sensor (the single arm unless the design's `[sensor]` says otherwise).
    pub sensor: AnySensor,
    /// The arms as the sensor sees them: one-way times of arm 13 and 12 (one arm: both
    /// halves of its round trip).
    pub sensor_arms: Arms,
    /// The repeater's controller `G_r = 2 pi ugf / s`.
    pub repeater_controller: Lti,
    /// The laser actuator `A = 1 / (1 + s / w_p)`.
    pub actuator: Lti,
    /// A pure delay in series with the master loop (s), 0 for none: the sum of the design's
    /// `[delays]` (actuator, phasemeter, transponder).
    pub loop_delay_s: f64,
    /// The noise sources (levels and switches), one per registered source.
    pub noise: Noise,
    /// Sample rates, lock time, guard.
    pub sim: SimSettings,
}

/// The repeater's controller `2 pi f_ugf / s`.
pub fn repeater_controller(ugf_hz: f64) -> Lti {
    Lti::Zpk {
        k: 2.0 * PI * ugf_hz,
        zeros: vec![],
        poles: vec![Complex64::new(0.0, 0.0)],
    }
}

/// A single-pole actuator with unity DC gain, `1/(1 + s/(2 pi f_pole))`.
pub fn actuator(pole_hz: f64) -> Lti {
    let w = 2.0 * PI * pole_hz;
    Lti::Zpk {
        k: w,
        zeros: vec![],
        poles: vec![Complex64::new(-w, 0.0)],
    }
}

/// The economized round-trip arm `T_econ(s) = s tau (1 + s/w_z) / prod(1 + s/w_p)`.
pub fn economized_arm(e: &EconArm, tau_s: f64) -> Lti {
    let wz = 2.0 * PI * e.zero_hz;
    let wp: Vec<f64> = e.poles_hz.iter().map(|p| 2.0 * PI * p).collect();
    Lti::Zpk {
        k: tau_s * wp.iter().product::<f64>() / wz,
        zeros: vec![Complex64::new(0.0, 0.0), Complex64::new(-wz, 0.0)],
        poles: wp.iter().map(|w| Complex64::new(-w, 0.0)).collect(),
    }
}

impl System {
    /// Builds the system of `design`. An error if the design's controller expressions name
    /// a stage it lacks (possible only after editing a parsed design's fields by hand).
    pub fn from_design(design: &Design) -> Result<System> {
        let controller = design.controller.to_lti(design)?;
        let economized_controller = match &design.economized_controller {
            Some(e) => Some(e.to_lti(design)?),
            None => None,
        };
        let link = &design.link;
        let arms: Vec<Arm> = if design.arms.is_empty() {
            vec![Arm {
                name: "arm".to_string(),
                round_trip_s: link.tau_s,
                economized: economized_arm(&link.economized, link.tau_s),
            }]
        } else {
            design
                .arms
                .iter()
                .map(|a| Arm {
                    name: a.name.clone(),
                    round_trip_s: 2.0 * a.tau_s,
                    economized: economized_arm(&link.economized, 2.0 * a.tau_s),
                })
                .collect()
        };
        let at = |k: &str| format!("{}: {k}", design.origin);
        let sensor_arms = match design.arms.as_slice() {
            [a, b] => Arms::with_keys(a.tau_s, b.tau_s, &at("arms[0]"), &at("arms[1]"))?,
            _ => {
                let half = arms[0].round_trip_s / 2.0;
                Arms::with_keys(half, half, &at("link.tau_s"), &at("link.tau_s"))?
            }
        };
        let sensor = sensor_of(design, &sensor_arms)?;
        Ok(System {
            controller,
            economized_controller,
            arms,
            sensor,
            sensor_arms,
            repeater_controller: repeater_controller(design.repeater.ugf_hz),
            actuator: actuator(design.actuator.pole_hz),
            loop_delay_s: design.delays.total(),
            noise: design.noise.clone(),
            sim: design.sim.clone(),
            design: design.clone(),
        })
    }

    /// Whether the analysis needs the null-aware scan ([`crate::response::scan`]) rather
    /// than the grid: two arms, a `[sensor]` section, or a round trip over 0.1 s (thousands
    /// of unity-gain crossings).
    pub fn needs_scan(&self) -> bool {
        self.arms.len() == 2 || self.design.sensor.is_some() || self.arm().round_trip_s > 0.1
    }

    /// The loop `L = G P_k exp(-s tau_loop)` of the master controller, the sensor and the
    /// arms, with the loop delays (for a single-arm design: `G (1 - exp(-s tau))`).
    pub fn two_arm_loop(&self) -> Result<TwoArmLoop> {
        TwoArmLoop::new(
            self.controller.clone(),
            self.sensor.clone(),
            self.sensor_arms,
            self.loop_delay_s,
        )
    }

    /// The design's name.
    pub fn name(&self) -> &str {
        &self.design.name
    }

    /// The arm the single loop closes over (the first).
    pub fn arm(&self) -> &Arm {
        &self.arms[0]
    }

    /// Whether the design is a two-arm one: two arms or a `[sensor]` section (its
    /// single-arm models run as, or refuse in favour of, the two-arm model).
    pub fn is_two_arm(&self) -> bool {
        self.arms.len() == 2 || self.design.sensor.is_some()
    }

    /// The model's sample rate (Hz) from the design's simulation settings.
    pub fn sample_rate_hz(&self, model: Model) -> f64 {
        model.sample_rate_hz(&self.sim)
    }

    /// The economized controller, or an error at the design's `economized_controller` when
    /// it states none.
    pub fn econ_controller(&self) -> Result<Lti> {
        self.economized_controller
            .clone()
            .ok_or_else(|| no_econ(&self.design))
    }

    fn with_loop_delay(&self, lp: Loop) -> Loop {
        if self.loop_delay_s != 0.0 {
            lp.with_extra_delay(self.loop_delay_s)
        } else {
            lp
        }
    }

    /// The delayed (high-fidelity) loop `L = G_m (1 - exp(-s tau))` (ideal repeater), with
    /// the loop delay if any.
    pub fn delayed_loop(&self) -> Loop {
        let lp = Loop::arm_locking(self.controller.clone(), self.arm().round_trip_s);
        self.with_loop_delay(lp)
    }

    /// The economized loop `L = G_econ T_econ`, if the design states an economized
    /// controller.
    pub fn econ_loop(&self) -> Option<Loop> {
        let g = self.economized_controller.clone()?;
        let arm = crate::response::Arm::Rational(self.arm().economized.clone());
        Some(self.with_loop_delay(Loop::new(g, arm)))
    }

    /// The single loop the Nyquist verdict judges for `model` (its
    /// [`crate::sim::Registered::ANALYSIS`]): the delayed loop (hifi) or the economized one
    /// (econ, `None` without an economized controller); `None` for the two-arm loop (a
    /// [`TwoArmLoop`], [`System::two_arm_loop`]).
    pub fn loop_of(&self, model: Model) -> Option<Loop> {
        match model.entry().analysis {
            AnalysisLoop::Delayed => Some(self.delayed_loop()),
            AnalysisLoop::Economized => self.econ_loop(),
            AnalysisLoop::TwoArm => None,
        }
    }

    /// The noise budget's inputs: every registered source at its level (the enabled ones),
    /// no Doppler ASD.
    pub fn budget_inputs(&self) -> BudgetInputs {
        BudgetInputs::new(
            &self.noise,
            self.design.repeater.ugf_hz,
            self.design.actuator.pole_hz,
        )
    }

    /// The warning to print before running `model` if the Nyquist criterion calls its loop
    /// unstable (`None` if stable). An error if the verdict cannot be computed or the design
    /// has no loop for `model`.
    pub fn stability_warning(&self, model: Model) -> Result<Option<String>> {
        let scanned = match model.entry().analysis {
            AnalysisLoop::TwoArm => true,
            AnalysisLoop::Delayed => self.needs_scan(),
            AnalysisLoop::Economized => false,
        };
        if scanned {
            // The verdict alone: the scan's walk without refining its crossings.
            let r = crate::response::scan::verdict(
                &self.two_arm_loop()?,
                &crate::response::scan::ScanSettings::default(),
            )?;
            return Ok((!r.stable).then(|| unstable(&self.design.name, model, r.encirclements)));
        }
        let lp = self.loop_of(model).ok_or_else(|| no_econ(&self.design))?;
        let grid = GridSettings::default();
        let v = nyquist(&lp, &frequency_grid(&grid, &lp.nulls(grid.f_max)))?;
        Ok((!v.stable).then(|| unstable(&self.design.name, model, v.encirclements)))
    }

    /// The simulation of `model` for `duration_s` seconds with noise seed `seed`: the
    /// controllers, arm, actuator, noise levels and switches, rate, lock time and guard of
    /// this system; no single-arm Doppler (set [`SimConfig::doppler`]). A design with two arms
    /// or a `[sensor]` section runs the two-arm model ([`Model::TwoArm`], whatever `model`
    /// says, unless it is econ), with its sensor, arms, loop delays and `[doppler]` per arm;
    /// `Model::TwoArm` on a one-arm design runs the single sensor on both halves of its arm.
    /// An error for the economized model of a design without an economized controller, or for
    /// a two-arm design's econ model. (The common part is set here; which model runs and its
    /// own part are the model's: [`crate::sim::Registered::runs_as`] and `configure`.)
    pub fn sim_config(&self, model: Model, duration_s: f64, seed: u64) -> Result<SimConfig> {
        let model = model.runs_as(self)?;
        let (laser, shot) = (self.noise.of::<Laser>(), self.noise.of::<Shot>());
        let arm = self.arm();
        let mut cfg = SimConfig {
            model,
            design_name: self.design.name.clone(),
            sample_rate_hz: self.sample_rate_hz(model),
            duration_s,
            seed,
            lock_time_s: self.sim.lock_time_s,
            guard_hz: self.sim.guard_hz,
            sources: Sources {
                master_laser: laser.enabled,
                repeater_laser: laser.enabled,
                master_shot: shot.enabled,
                repeater_shot: shot.enabled,
            },
            laser_noise: laser.law,
            shot_noise: shot.law,
            doppler: DopplerInput::ZERO,
            controller: self.controller.clone(),
            repeater_controller: self.repeater_controller.clone(),
            actuator: self.actuator.clone(),
            arm: arm.economized.clone(),
            tau_s: arm.round_trip_s,
            two_arm: None,
        };
        // The model's own part: econ's controller, the two-arm sections.
        model.configure(self, &mut cfg)?;
        Ok(cfg)
    }
}

fn unstable(name: &str, model: Model, encirclements: i64) -> String {
    format!(
        "warning: design '{name}' is closed-loop unstable in the {} model (Nyquist: \
         {encirclements} encirclement(s) of -1); the run will likely diverge",
        model.name()
    )
}

/// The design's sensor on `arms`: its stated filters (stage expressions) or the defaults.
fn sensor_of(design: &Design, arms: &Arms) -> Result<AnySensor> {
    let Some(spec) = &design.sensor else {
        return Ok(Single.into());
    };
    let lti = |e: &Option<crate::design::Expr>| -> Result<Option<Lti>> {
        e.as_ref().map(|e| e.to_lti(design)).transpose()
    };
    let key = |k: &str| format!("{}: sensor.{k}", design.origin);
    Ok(match spec.kind.as_str() {
        "dual" => Dual::new(arms, lti(&spec.e)?, &key("e"))?.into(),
        "modified-dual" => Mdal::new(
            arms,
            lti(&spec.e)?,
            lti(&spec.crossover_c)?,
            lti(&spec.crossover_d)?,
            &format!("{}: sensor", design.origin),
        )?
        .into(),
        other => AnySensor::by_name(other, arms, &key("kind"))?,
    })
}

fn no_econ(d: &Design) -> Error {
    Error::input(
        format!("{}: economized_controller", d.origin),
        "the economized model needs an `economized_controller` \
         (the controller without stage 3); the design states none",
    )
}
