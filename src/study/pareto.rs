//! Pareto fronts of the tuner (`armlock tune --pareto REQ=v1,v2,...`): one tuning per value
//! of one requirement's limit (e.g. `max_enhancement_db=3,4.5,6,9`), each point the best
//! design found under that limit, with its worst predicted locked noise over the curve
//! requirement's band and the floor no master controller goes below ([`super::floor`]).
//! Shows what relaxing one claim buys for another, and where no relaxation helps.

use super::floor::{conflict, Conflict};
use super::tune::{tune, worst_locked_noise, Point, Problem};
use crate::plot::{Axis, Color, Figure, Panel, Series, Style, PALETTE};
use crate::requirements::{Range, Requirements};
use crate::system::System;
use crate::{Error, Result};
use serde::Serialize;

/// The limits `--pareto` can vary.
pub const LIMITS: &str = "max_enhancement_db, max_pulling_hz, min_phase_margin_deg, \
     lower_ugf_hz.min, lower_ugf_hz.max, lower_pm_deg.min, lower_pm_deg.max";

/// `REQ=v1,v2,...`: the requirement limit and its values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep {
    /// The limit's name (one of [`LIMITS`]).
    pub limit: String,
    /// Its values.
    pub values: Vec<f64>,
}

impl Sweep {
    /// Parses `REQ=v1,v2,...`.
    pub fn parse(s: &str) -> Result<Sweep> {
        let bad = |m: String| Error::input(format!("--pareto {s}"), m);
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| bad("expected REQ=v1,v2,...".into()))?;
        let limit = k.trim().to_string();
        if !LIMITS.split(", ").any(|n| n.trim() == limit) {
            return Err(bad(format!(
                "unknown limit `{limit}`; expected one of {LIMITS}"
            )));
        }
        let values = v
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|y| y.is_finite())
                    .ok_or_else(|| bad(format!("`{x}` is not a number")))
            })
            .collect::<Result<Vec<f64>>>()?;
        if values.is_empty() || values.len() > 50 {
            return Err(bad("expected 1 to 50 values".into()));
        }
        Ok(Sweep { limit, values })
    }

    /// The metric the limit bounds, as measured at a point.
    pub fn measured(&self, m: &crate::study::Metrics) -> Option<f64> {
        match self.limit.as_str() {
            "max_enhancement_db" => m.max_enhancement_db,
            "max_pulling_hz" => m.pulling_hz,
            "min_phase_margin_deg" => m.min_pm_deg,
            "lower_ugf_hz.min" | "lower_ugf_hz.max" => m.lower_ugf_hz,
            _ => m.lower_pm_deg,
        }
    }

    /// `r` with the limit set to `v`.
    pub fn apply(&self, r: &Requirements, v: f64) -> Requirements {
        let mut r = r.clone();
        let range = |x: &mut Option<Range>, min: bool| {
            let mut g = x.unwrap_or(Range {
                min: None,
                max: None,
            });
            if min {
                g.min = Some(v);
            } else {
                g.max = Some(v);
            }
            *x = Some(g);
        };
        match self.limit.as_str() {
            "max_enhancement_db" => {
                r.max_enhancement_db = Some(v);
                r.max_noise_amplification = None;
            }
            "max_pulling_hz" => r.max_pulling_hz = Some(v),
            "min_phase_margin_deg" => r.min_phase_margin_deg = Some(v),
            "lower_ugf_hz.min" => range(&mut r.lower_ugf_hz, true),
            "lower_ugf_hz.max" => range(&mut r.lower_ugf_hz, false),
            "lower_pm_deg.min" => range(&mut r.lower_pm_deg, true),
            _ => range(&mut r.lower_pm_deg, false),
        }
        r
    }
}

/// One point of a front.
#[derive(Debug, Clone, Serialize)]
pub struct FrontPoint {
    /// The limit's value.
    pub limit: f64,
    /// The best point found under it.
    pub point: Point,
    /// Every requirement but the curves met.
    pub feasible: bool,
    /// Every requirement met (the curves judged at the worst point of the band).
    pub meets_all: bool,
    /// Worst predicted locked noise over the band (Hz/sqrt(Hz)) and where (Hz).
    pub worst_noise: (f64, f64),
}

/// A front and the floor.
#[derive(Debug, Clone, Serialize)]
pub struct Front {
    /// What was varied.
    pub sweep: Sweep,
    /// The band of the locked noise (the first curve requirement's, else 1-100 Hz).
    pub band: (f64, f64),
    /// The points, in the order of the values.
    pub points: Vec<FrontPoint>,
    /// The curve requirements against the floor (the floor depends on the repeater, the
    /// arm and the noise, not on the free keys of the master controller).
    pub conflicts: Vec<Conflict>,
}

/// Runs the tuner once per value of `sweep` (same seed; from the design, or from the
/// previous value's result when that meets the new limit), the curve requirements left out
/// of the constraints and measured instead.
pub fn front(p: &Problem, sweep: &Sweep, progress: &(dyn Fn() + Sync)) -> Result<Front> {
    let curves = p
        .requirements
        .curves
        .iter()
        .enumerate()
        .map(|(i, c)| c.resolve(&format!("requirements.curves[{i}]")))
        .collect::<Result<Vec<_>>>()?;
    let band = curves
        .first()
        .map_or((1.0, 100.0), |c| (c.band_hz[0], c.band_hz[1]));
    let sys = System::from_design(&p.design)?;
    let conflicts = curves.iter().map(|c| conflict(&sys, c)).collect();
    let mut points: Vec<FrontPoint> = Vec::new();
    for &v in &sweep.values {
        // The curves are what the front measures (the y axis, best with the
        // `locked-noise` objective): as constraints they would never pass and their
        // violation would outrank every other requirement.
        let mut requirements = sweep.apply(&p.requirements, v);
        requirements.curves.clear();
        let mut sub = Problem {
            design: p.design.clone(),
            free: p.free.clone(),
            requirements,
            objective: p.objective.clone(),
            settings: p.settings.clone(),
            starts: p.starts,
            max_evals: p.max_evals,
            seed: p.seed,
        };
        // Continuation: start from the previous point's values when they meet this
        // limit too, so a relaxed limit never ends worse than a tighter one.
        if let Some(prev) = points.last() {
            if sub.evaluate(&prev.point.values).violation == 0.0 {
                for (f, &x) in sub.free.iter_mut().zip(&prev.point.values) {
                    f.start = x;
                }
            }
        }
        let t = tune(&sub, progress)?;
        let best = t.best;
        let d = p.design.with_overrides(&sub.overrides(&best.values))?;
        let s = System::from_design(&d)?;
        let worst = worst_locked_noise(&s.delayed_loop(), &s.budget_inputs(), band);
        let feasible = !best.verdicts.is_empty() && best.violation == 0.0;
        // Flat curves (as the paper's): the worst point against the curve there.
        let meets_all = feasible && curves.iter().all(|c| worst.0 <= c.at(worst.1));
        points.push(FrontPoint {
            limit: v,
            point: best,
            feasible,
            meets_all,
            worst_noise: worst,
        });
    }
    Ok(Front {
        sweep: sweep.clone(),
        band,
        points,
        conflicts,
    })
}

impl Front {
    /// `pareto.csv`: one row per value.
    pub fn csv(&self, keys: &[String]) -> String {
        let mut s = format!(
            "{},feasible,meets_all,violation,objective,worst_locked_noise_hz_rthz,worst_at_hz,floor_hz_rthz,lower_ugf_hz,lower_pm_deg,max_enhancement_db,pulling_hz",
            self.sweep.limit
        );
        for k in keys {
            s.push(',');
            s.push_str(k);
        }
        s.push('\n');
        let floor = self.conflicts.first().map_or(f64::NAN, |c| c.floor);
        let o = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
        for p in &self.points {
            let m = &p.point.metrics;
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}",
                p.limit,
                p.feasible,
                p.meets_all,
                p.point.violation,
                p.point.objective,
                p.worst_noise.0,
                p.worst_noise.1,
                floor,
                o(m.lower_ugf_hz),
                o(m.lower_pm_deg),
                o(m.max_enhancement_db),
                o(m.pulling_hz),
            ));
            for v in &p.point.values {
                s.push_str(&format!(",{v}"));
            }
            s.push('\n');
        }
        s
    }

    /// The figure: worst locked noise over the band against the limit (feasible points
    /// blue, others red), the floor and the curve's level; below, the limited quantity
    /// each point reached.
    pub fn figure(&self, objective: &str) -> Figure {
        let xs: Vec<f64> = self.points.iter().map(|p| p.limit).collect();
        let ys: Vec<f64> = self.points.iter().map(|p| p.worst_noise.0).collect();
        let (lo, hi) = self.band;
        let mut top = Panel::new(
            Axis::linear(self.sweep.limit.clone()),
            Axis::linear(format!("Worst locked noise {lo}-{hi} Hz [Hz/rtHz]")),
        )
        .title(format!("objective {objective}"))
        .series(Series::line("best found (budget)", &xs, &ys).color(PALETTE[0]));
        let pick = |f: &dyn Fn(&FrontPoint) -> bool| -> (Vec<f64>, Vec<f64>) {
            self.points
                .iter()
                .filter(|p| f(p) && p.worst_noise.0.is_finite())
                .map(|p| (p.limit, p.worst_noise.0))
                .unzip()
        };
        let (fx, fy) = pick(&|p| p.feasible);
        if !fx.is_empty() {
            top = top.series(Series::points("meets the other claims", &fx, &fy).color(PALETTE[0]));
        }
        let (ix, iy) = pick(&|p| !p.feasible);
        if !ix.is_empty() {
            top = top.series(Series::points("fails another claim", &ix, &iy).color(Color::RED));
        }
        for c in &self.conflicts {
            top = top.hline(
                c.floor,
                Style::new().color(PALETTE[2]).dashed(),
                format!(
                    "floor, any controller ({:.1} at {:.3} Hz)",
                    c.floor, c.worst_hz
                ),
            );
            top = top.hline(
                c.limit,
                Style::new().color(Color::BLACK).dotted(),
                format!("{} ({:.0})", c.name, c.limit),
            );
        }
        // Below: the limited quantity each point reached against its limit (on the dashed
        // line: the limit is what stops the tuner).
        let reached: Vec<f64> = self
            .points
            .iter()
            .map(|p| self.sweep.measured(&p.point.metrics).unwrap_or(f64::NAN))
            .collect();
        let bottom = Panel::new(
            Axis::linear(self.sweep.limit.clone()),
            Axis::linear(format!("{} reached", self.sweep.limit)),
        )
        .series(Series::points("best found", &xs, &reached).color(PALETTE[1]))
        .series(
            Series::line("= limit", &xs, &xs)
                .color(Color::BLACK)
                .dashed(),
        );
        // (short enough for 900 px; the objective is the top panel's title)
        Figure::new(format!(
            "Pareto front: worst locked noise vs {}",
            self.sweep.limit
        ))
        .size(900, 900)
        .share_x()
        .panel(top)
        .panel(bottom)
    }
}
