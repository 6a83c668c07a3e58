//! The noise budget (docs/model.md section 3): the locked master laser's frequency noise as the
//! sum of each source through its own path, for the high-fidelity loop with its repeater.
//!
//! **Paths**, derived from the sign convention (phasemeter = local - incoming + shot,
//! controller commands `-G(beat)`, actuator `A`, repeater controller `G_r`):
//! the repeater's laser is `nu_r = nu_r,free / (1 + G_r A) + C (nu_m(t - tau/2) - n_r)` with
//! `C = G_r A / (1 + G_r A)`; the master beat note is
//! `e_m = nu_m - nu_r(t - tau/2) + n_m + Doppler`, so with `C ~ 1` (the ideal repeater of
//! `T_arm`) `nu_m (1 + G T_arm) = nu_m,free + G e^{-s tau/2} nu_r,free/(1 + G_r A)
//! - G e^{-s tau/2} C n_r - G n_m - G D`. In magnitudes (delays drop out):
//!
//! | source | path |
//! |---|---|
//! | master laser | `|1/(1+L)| ASD_free` |
//! | repeater residual | `|G/(1+L)| |1/(1+G_r A)| ASD_free,r` |
//! | master shot | `|G/(1+L)| ASD_shot` |
//! | repeater shot | `|G/(1+L)| |G_r A/(1+G_r A)| ASD_shot` |
//! | Doppler pulling | `|G/(1+L)| ASD_Dop` |
//!
//! The sources are independent, so the total is their root-sum-square.
//!
//! The sources and their paths are not listed here: each is a registered
//! [`crate::noise::NoiseSource`] (`src/noise/`), whose terms give the path as a function of
//! the loop's magnitudes ([`crate::noise::Paths`]); [`noise_budget`] sums whatever
//! [`BudgetInputs::sources`] holds. Only the Doppler, an input rather than a `[noise]`
//! source, is a term of its own.

use super::Loop;
use crate::noise::{Paths, SourceEntry, SOURCES};
use num_complex::Complex64;
use serde::ser::{Serialize, SerializeMap, Serializer};
use std::f64::consts::PI;

pub use crate::noise::PowerLaw;

/// One source of the budget: its registry entry and its level (`None`: disabled, its terms
/// are zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BudgetSource {
    /// What the source is and how it reaches the master laser.
    pub entry: SourceEntry,
    /// Its level, if enabled.
    pub level: Option<PowerLaw>,
}

/// What the budget needs besides the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetInputs {
    /// The sources, in budget order (every registered one, from the design's `[noise]`).
    pub sources: Vec<BudgetSource>,
    /// Repeater loop unity-gain frequency (Hz) of `G_r = 2 pi f_ugf / s`.
    pub repeater_ugf_hz: f64,
    /// Actuator pole (Hz) of `A = 1/(1 + s/(2 pi f_a))`.
    pub actuator_pole_hz: f64,
    /// A round-trip Doppler ASD on a grid (Hz, Hz/sqrt(Hz)), interpolated log-log.
    pub doppler: Option<(Vec<f64>, Vec<f64>)>,
}

impl BudgetInputs {
    /// The inputs of a design's noise sections: every registered source at its level (the
    /// enabled ones), the repeater's unity-gain frequency and the actuator's pole; no Doppler.
    pub fn new(noise: &crate::design::Noise, repeater_ugf_hz: f64, actuator_pole_hz: f64) -> Self {
        BudgetInputs {
            sources: SOURCES
                .iter()
                .map(|e| BudgetSource {
                    entry: *e,
                    level: noise.get(e.key).and_then(|n| n.active()),
                })
                .collect(),
            repeater_ugf_hz,
            actuator_pole_hz,
            doppler: None,
        }
    }

    /// The level of source `key`, if it is present and enabled.
    pub fn level(&self, key: &str) -> Option<PowerLaw> {
        self.sources
            .iter()
            .find(|s| s.entry.key == key)
            .and_then(|s| s.level)
    }
}

impl Default for BudgetInputs {
    /// The design sections' defaults (docs/model.md's numbers).
    fn default() -> Self {
        BudgetInputs::new(
            &crate::design::Noise::default(),
            crate::design::Repeater::default().ugf_hz,
            crate::design::Actuator::default().pole_hz,
        )
    }
}

/// One curve of the budget: a source's term ([`crate::noise::Term`]) on the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetCurve {
    /// The term's registered name (`master_laser`).
    pub name: &'static str,
    /// Its legend in the figure.
    pub label: &'static str,
    /// A reference curve, not part of the total.
    pub reference: bool,
    /// Drawn dashed.
    pub dashed: bool,
    /// Its ASD (Hz/sqrt(Hz)) on the grid.
    pub asd: Vec<f64>,
}

/// The budget's curves (Hz/sqrt(Hz)) on the frequency grid `f`.
///
/// Serialised as one object: `f`, each curve by its name, `doppler`, `total`.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseBudget {
    /// Frequencies (Hz).
    pub f: Vec<f64>,
    /// Every source's terms, in budget order (for the registered sources: `free_running`,
    /// `master_laser`, `repeater_residual`, `master_shot`, `repeater_shot`).
    pub curves: Vec<BudgetCurve>,
    /// Doppler pulling through `G/(1+L)` (empty if no Doppler ASD was given).
    pub doppler: Vec<f64>,
    /// Root-sum-square of all sources.
    pub total: Vec<f64>,
}

impl NoiseBudget {
    /// The curve called `name` (a term, `doppler` or `total`); empty if there is none.
    pub fn curve(&self, name: &str) -> &[f64] {
        match name {
            "doppler" => &self.doppler,
            "total" => &self.total,
            _ => self
                .curves
                .iter()
                .find(|c| c.name == name)
                .map_or(&[], |c| &c.asd),
        }
    }

    /// Every curve with its name: the terms, then `doppler` and `total` (the order of
    /// budget.csv).
    pub fn columns(&self) -> Vec<(&'static str, &[f64])> {
        let mut v: Vec<(&'static str, &[f64])> =
            self.curves.iter().map(|c| (c.name, &c.asd[..])).collect();
        v.push(("doppler", &self.doppler));
        v.push(("total", &self.total));
        v
    }

    /// The largest source (a non-reference term or the Doppler) at index `i`, with its name.
    pub fn dominant(&self, i: usize) -> (&'static str, f64) {
        let terms = self.curves.iter().filter(|c| !c.reference);
        let mut best = ("none", 0.0);
        for (name, col) in terms
            .map(|c| (c.name, &c.asd))
            .chain([("doppler", &self.doppler)])
        {
            if let Some(&v) = col.get(i) {
                if v > best.1 {
                    best = (name, v);
                }
            }
        }
        best
    }
}

impl Serialize for NoiseBudget {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.curves.len() + 3))?;
        m.serialize_entry("f", &self.f)?;
        for c in &self.curves {
            m.serialize_entry(c.name, &c.asd)?;
        }
        m.serialize_entry("doppler", &self.doppler)?;
        m.serialize_entry("total", &self.total)?;
        m.end()
    }
}

/// Log-log interpolation of `(x, y)` at `f` (0 outside the grid).
fn interp_loglog(x: &[f64], y: &[f64], f: f64) -> f64 {
    let i = x.partition_point(|&v| v < f);
    if i == 0 || i >= x.len() {
        return if i < x.len() && x[i] == f { y[i] } else { 0.0 };
    }
    let (x0, x1, y0, y1) = (x[i - 1], x[i], y[i - 1], y[i]);
    if x0 > 0.0 && y0 > 0.0 && y1 > 0.0 {
        let t = (f / x0).ln() / (x1 / x0).ln();
        (y0.ln() + t * (y1 / y0).ln()).exp()
    } else {
        y0 + (y1 - y0) * (f - x0) / (x1 - x0)
    }
}

/// The noise budget of `lp` on the grid `f` (Hz, positive): each source's terms, the Doppler
/// and their root-sum-square. See the module doc for the paths.
pub fn noise_budget(lp: &Loop, inputs: &BudgetInputs, f: &[f64]) -> NoiseBudget {
    let n = f.len();
    let curves = inputs
        .sources
        .iter()
        .flat_map(|s| s.entry.terms)
        .map(|t| BudgetCurve {
            name: t.name,
            label: t.label,
            reference: t.reference,
            dashed: t.dashed,
            asd: Vec::with_capacity(n),
        })
        .collect();
    let mut b = NoiseBudget {
        f: f.to_vec(),
        curves,
        doppler: Vec::new(),
        total: Vec::with_capacity(n),
    };
    for &fi in f {
        let p = lp.point(fi);
        let s = Complex64::new(0.0, 2.0 * PI * fi);
        let gr = 2.0 * PI * inputs.repeater_ugf_hz / s;
        let a = 1.0 / (1.0 + s / (2.0 * PI * inputs.actuator_pole_hz));
        let paths = Paths {
            f: fi,
            closed: p.closed.norm(),
            controller_closed: p.controller_closed.norm(),
            repeater_closed: (1.0 / (1.0 + gr * a)).norm(),
            repeater_complementary: (gr * a / (1.0 + gr * a)).norm(),
        };
        // Summed in budget order, so the total is the same number however many sources.
        let mut tot = 0.0;
        let mut k = 0;
        for src in &inputs.sources {
            let asd = src.level.map_or(0.0, |l| (src.entry.asd)(&l, fi));
            for t in src.entry.terms {
                let v = (t.transfer)(&paths) * asd;
                if !t.reference {
                    tot += v * v;
                }
                b.curves[k].asd.push(v);
                k += 1;
            }
        }
        if let Some((df, da)) = &inputs.doppler {
            let d = paths.controller_closed * interp_loglog(df, da, fi);
            tot += d * d;
            b.doppler.push(d);
        }
        b.total.push(tot.sqrt());
    }
    b
}
