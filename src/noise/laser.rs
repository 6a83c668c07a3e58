//! Free-running laser frequency noise, of the master's and the repeater's laser alike
//! (docs/model.md section 3).

use super::{NoiseSource, Paths, PowerLaw, Term};

/// Free-running frequency noise of each laser: 40 kHz/sqrt(Hz) at 1 Hz, `~ 1/f`, by default.
///
/// In the budget: the master's own noise through `|1/(1+L)|` (the paper's "gain limit"),
/// and the repeater's residual (what its loop leaves, `|1/(1+G_r A)|`) through `|G/(1+L)|`;
/// plus the free-running ASD itself as a reference curve.
#[derive(Debug, Clone, Copy)]
pub struct Laser;

impl NoiseSource for Laser {
    const KEY: &'static str = "laser";
    const SUMMARY: &'static str =
        "free-running frequency noise of each laser, Hz/sqrt(Hz) (default 40e3 / f)";
    const DEFAULT: PowerLaw = PowerLaw {
        asd_at_1hz: 40e3,
        exponent: -1,
    };
    const TERMS: &'static [Term] = &[
        Term {
            name: "free_running",
            label: "free-running laser",
            reference: true,
            dashed: false,
            transfer: |_| 1.0,
        },
        Term {
            name: "master_laser",
            label: "master laser |1/(1+L)|",
            reference: false,
            dashed: false,
            transfer: |p: &Paths| p.closed,
        },
        Term {
            name: "repeater_residual",
            label: "repeater residual |G/(1+L)|/(1+G_r A)",
            reference: false,
            dashed: false,
            transfer: |p: &Paths| p.controller_closed * p.repeater_closed,
        },
    ];
}
