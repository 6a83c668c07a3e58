//! Phasemeter shot noise, of the master's and the repeater's phasemeter alike (docs/model.md
//! section 3).

use super::{NoiseSource, Paths, PowerLaw, Term};

/// Shot noise of each phasemeter, as frequency: 43 uHz/sqrt(Hz) at 1 Hz, `~ f`, by default.
///
/// In the budget: the master's through `|G/(1+L)|`, and the repeater's through its loop's
/// `|G_r A/(1+G_r A)|` and then `|G/(1+L)|`.
#[derive(Debug, Clone, Copy)]
pub struct Shot;

impl NoiseSource for Shot {
    const KEY: &'static str = "shot";
    const SUMMARY: &'static str = "shot noise of each phasemeter, Hz/sqrt(Hz) (default 43e-6 * f)";
    const DEFAULT: PowerLaw = PowerLaw {
        asd_at_1hz: 43e-6,
        exponent: 1,
    };
    const TERMS: &'static [Term] = &[
        Term {
            name: "master_shot",
            label: "master shot |G/(1+L)|",
            reference: false,
            dashed: false,
            transfer: |p: &Paths| p.controller_closed,
        },
        Term {
            name: "repeater_shot",
            label: "repeater shot",
            reference: false,
            dashed: true,
            transfer: |p: &Paths| p.controller_closed * p.repeater_complementary,
        },
    ];
}
