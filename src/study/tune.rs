//! The tuner: values of some design keys (`--free KEY[=lo:hi]`) that meet a set of
//! [`Requirements`] and maximise a named [`Objective`].
//!
//! Method (our own, small and predictable): multi-start Nelder-Mead in normalised
//! coordinates `u` in `[0, 1]^n` (log of the value for positive bounds, linear otherwise),
//! points projected onto the bounds. Constraints are explicit, never a penalty weight: two
//! points are ranked by total constraint violation first (the sum over failed requirements
//! of `-ln margin`, a missing measurement counting 10) and by the objective only when both
//! are feasible. Nelder-Mead needs only comparisons, so this lexicographic order is its
//! "function". Start 0 is the design itself; the others are drawn from a seeded generator,
//! so the same seed gives the same result; starts run in parallel (rayon) and are merged in
//! start order.

use crate::design::{Design, Override};
use crate::requirements::{Requirements, Verdict};
use crate::study::metrics::{metrics_judged, MetricSettings, Metrics, Status};
use crate::system::System;
use crate::{Error, Result};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::Serialize;
use std::cmp::Ordering;

/// One freed key and its bounds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Free {
    /// Dotted key, as for `--set` (`stages.G0.k`, `stages.G3.branches[2].k`).
    pub key: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// The design's value.
    pub start: f64,
    /// Searched in log (both bounds > 0).
    pub log: bool,
}

impl Free {
    /// Parses `KEY` or `KEY=lo:hi` against `design` (the key must be a number in its file;
    /// without bounds: a factor 10 either side of a positive value).
    pub fn parse(spec: &str, design: &Design) -> Result<Free> {
        let bad = |m: String| Error::input(format!("--free {spec}"), m);
        let (key, range) = match spec.split_once('=') {
            Some((k, r)) => (k.trim(), Some(r.trim())),
            None => (spec.trim(), None),
        };
        if key.is_empty() {
            return Err(bad("expected KEY or KEY=lo:hi".into()));
        }
        let start = value_of(&design.source_text, key).map_err(&bad)?;
        let (lo, hi) = match range {
            Some(r) => {
                let (a, b) = r
                    .split_once(':')
                    .ok_or_else(|| bad(format!("`{r}`: expected lo:hi")))?;
                let num = |x: &str| {
                    x.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(format!("`{x}` is not a number")))
                };
                (num(a)?, num(b)?)
            }
            None if start > 0.0 => (start / 10.0, start * 10.0),
            None => {
                return Err(bad(format!(
                    "the value {start} is not > 0: give bounds, KEY=lo:hi"
                )))
            }
        };
        if lo > hi {
            return Err(bad(format!("lo > hi ({lo} > {hi})")));
        }
        Ok(Free {
            key: key.to_string(),
            lo,
            hi,
            start,
            log: lo > 0.0,
        })
    }

    fn u_of(&self, x: f64) -> f64 {
        if self.hi == self.lo {
            return 0.0;
        }
        let u = if self.log {
            (x.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (x - self.lo) / (self.hi - self.lo)
        };
        u.clamp(0.0, 1.0)
    }

    fn value_at_u(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }
}

/// The number at `key` in a design's TOML text (errors say why not).
pub fn value_of(text: &str, key: &str) -> std::result::Result<f64, String> {
    let doc: toml::Table = text.parse().map_err(|e| format!("design not TOML: {e}"))?;
    let mut cur = toml::Value::Table(doc);
    for part in key.split('.') {
        let (name, idx) = match part.split_once('[') {
            Some((n, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|i| i.parse::<usize>().ok())
                    .ok_or_else(|| format!("`{part}`: expected NAME[INDEX]"))?;
                (n, Some(i))
            }
            None => (part, None),
        };
        cur = cur
            .get(name)
            .cloned()
            .ok_or_else(|| format!("`{key}` is not in the design file (`{name}` missing)"))?;
        if let Some(i) = idx {
            cur = cur
                .get(i)
                .cloned()
                .ok_or_else(|| format!("`{key}`: no entry [{i}]"))?;
        }
    }
    match cur {
        toml::Value::Float(x) => Ok(x),
        toml::Value::Integer(i) => Ok(i as f64),
        other => Err(format!(
            "`{key}` is not a number (it is a {})",
            other.type_str()
        )),
    }
}

/// What the tuner maximises.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Objective {
    /// `min-suppression:LO:HI`: the smallest suppression over the band (dB).
    MinSuppression(f64, f64),
    /// `min-pm`: the smallest phase margin (deg).
    MinPm,
    /// `lower-pm`: the phase margin at the lower UGF (deg).
    LowerPm,
    /// `enhancement`: minus the largest noise enhancement (dB).
    Enhancement,
    /// `pulling`: minus the Doppler pulling (MHz).
    Pulling,
    /// `upper-ugf:F`: minus `|ln(f_upper / F)|` (hits a target upper UGF).
    UpperUgf(f64),
    /// `locked-noise:LO:HI`: minus the worst predicted locked noise (the budget's total,
    /// Hz/sqrt(Hz)) over the band ([`worst_locked_noise`]).
    LockedNoise(f64, f64),
}

/// The objective names, for errors and help.
pub const OBJECTIVES: &str =
    "min-suppression:LO:HI, min-pm, lower-pm, enhancement, pulling, upper-ugf:F, locked-noise:LO:HI";

impl Objective {
    /// Parses a name (see [`OBJECTIVES`]).
    pub fn parse(s: &str) -> Result<Objective> {
        let bad = |m: &str| Error::input(format!("--objective {s}"), m.to_string());
        let parts: Vec<&str> = s.split(':').collect();
        let num = |x: &str| {
            x.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| bad(&format!("`{x}` is not a positive number")))
        };
        match parts.as_slice() {
            ["min-suppression", a, b] => {
                let (a, b) = (num(a)?, num(b)?);
                if a >= b {
                    return Err(bad("expected LO < HI"));
                }
                Ok(Objective::MinSuppression(a, b))
            }
            ["locked-noise", a, b] => {
                let (a, b) = (num(a)?, num(b)?);
                if a >= b {
                    return Err(bad("expected LO < HI"));
                }
                Ok(Objective::LockedNoise(a, b))
            }
            ["min-pm"] => Ok(Objective::MinPm),
            ["lower-pm"] => Ok(Objective::LowerPm),
            ["enhancement"] => Ok(Objective::Enhancement),
            ["pulling"] => Ok(Objective::Pulling),
            ["upper-ugf", f] => Ok(Objective::UpperUgf(num(f)?)),
            _ => Err(bad(&format!(
                "unknown objective; expected one of {OBJECTIVES}"
            ))),
        }
    }

    /// The value for metrics `m` (larger is better; `-inf` when undefined).
    pub fn value(&self, m: &Metrics) -> f64 {
        let v = match self {
            Objective::MinSuppression(..) => m.min_suppression_db,
            Objective::MinPm => m.min_pm_deg,
            Objective::LowerPm => m.lower_pm_deg,
            Objective::Enhancement => m.max_enhancement_db.map(|x| -x),
            Objective::Pulling => m.pulling_hz.map(|x| -x / 1e6),
            Objective::UpperUgf(f) => m.upper_ugf_hz.map(|u| -(u / f).ln().abs()),
            // Needs the loop: Problem::evaluate computes it.
            Objective::LockedNoise(..) => None,
        };
        v.filter(|x| !x.is_nan()).unwrap_or(f64::NEG_INFINITY)
    }
}

/// A tuning problem.
pub struct Problem {
    /// The design tuned.
    pub design: Design,
    /// The freed keys.
    pub free: Vec<Free>,
    /// The requirements.
    pub requirements: Requirements,
    /// The objective.
    pub objective: Objective,
    /// Metric settings (band, pulling); the band is set from a suppression objective.
    pub settings: MetricSettings,
    /// Number of starts (start 0 is the design).
    pub starts: usize,
    /// Evaluations per start.
    pub max_evals: usize,
    /// Seed of the random starts.
    pub seed: u64,
}

/// One evaluated point.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// The values of the free keys.
    pub values: Vec<f64>,
    /// Total constraint violation (0: feasible).
    pub violation: f64,
    /// The objective (larger is better).
    pub objective: f64,
    /// The metrics.
    pub metrics: Metrics,
    /// Every requirement's verdict.
    pub verdicts: Vec<Verdict>,
}

impl Point {
    /// Feasibility first, then the objective (`Less` = better).
    pub fn better(&self, o: &Point) -> Ordering {
        rank(self.violation, self.objective, o.violation, o.objective)
    }
}

fn rank(va: f64, oa: f64, vb: f64, ob: f64) -> Ordering {
    va.total_cmp(&vb).then(ob.total_cmp(&oa))
}

/// The result of [`tune`].
#[derive(Debug, Clone, Serialize)]
pub struct Tuned {
    /// The design as given.
    pub before: Point,
    /// The best point found.
    pub best: Point,
    /// The best point of each start, in start order.
    pub per_start: Vec<Point>,
    /// Evaluations in all.
    pub evaluations: usize,
}

/// A failed verdict's share of the violation: `-ln margin` for a margin short of 1; 10 for
/// a failure without one (a missing measurement, or a loop that is not stable, whose
/// steady-state verdicts fail whatever their margin).
fn violation_of(v: &Verdict) -> f64 {
    if v.margin > 0.0 && v.margin < 1.0 {
        (-v.margin.ln()).max(1e-12)
    } else {
        10.0
    }
}

impl Problem {
    /// The `--set` overrides of values `x`.
    pub fn overrides(&self, x: &[f64]) -> Vec<Override> {
        self.free
            .iter()
            .zip(x)
            .map(|(f, v)| (f.key.clone(), format!("{v:e}")))
            .collect()
    }

    /// Evaluates values `x` of the free keys.
    pub fn evaluate(&self, x: &[f64]) -> Point {
        let fail = |m: Metrics| Point {
            values: x.to_vec(),
            violation: 1e9,
            objective: f64::NEG_INFINITY,
            metrics: m,
            verdicts: Vec::new(),
        };
        let d = match self.design.with_overrides(&self.overrides(x)) {
            Ok(d) => d,
            Err(e) => return fail(Metrics::failed(Status::Invalid, e.to_string())),
        };
        let sys = match System::from_design(&d) {
            Ok(s) => s,
            Err(e) => return fail(Metrics::failed(Status::Invalid, e.to_string())),
        };
        // The one judge on the same analysis as the metrics.
        let (m, verdicts) = metrics_judged(&sys, &self.settings, &self.requirements);
        let verdicts = match verdicts {
            Ok(v) => v,
            Err(e) => return fail(Metrics::failed(Status::Failed, e.to_string())),
        };
        let lp = sys.delayed_loop();
        let violation = verdicts.iter().filter(|v| !v.pass).map(violation_of).sum();
        let objective = match self.objective {
            Objective::LockedNoise(lo, hi) => {
                -worst_locked_noise(&lp, &sys.budget_inputs(), (lo, hi)).0
            }
            _ => self.objective.value(&m),
        };
        Point {
            values: x.to_vec(),
            violation,
            objective,
            metrics: m,
            verdicts,
        }
    }

    /// Nelder-Mead from `u0` (normalised), at most `max_evals` evaluations.
    fn nelder_mead(&self, u0: Vec<f64>, progress: &(dyn Fn() + Sync)) -> (Point, usize) {
        let n = u0.len();
        let eval = |u: &[f64]| -> Point {
            progress();
            let x: Vec<f64> = self
                .free
                .iter()
                .zip(u)
                .map(|(f, &v)| f.value_at_u(v))
                .collect();
            let mut p = self.evaluate(&x);
            p.values = x;
            p
        };
        let clamp = |u: Vec<f64>| u.into_iter().map(|v| v.clamp(0.0, 1.0)).collect::<Vec<_>>();
        let mut simplex: Vec<(Vec<f64>, Point)> = Vec::with_capacity(n + 1);
        let p0 = eval(&u0);
        simplex.push((u0.clone(), p0));
        for i in 0..n {
            let mut u = u0.clone();
            u[i] = if u[i] + 0.1 <= 1.0 {
                u[i] + 0.1
            } else {
                u[i] - 0.1
            };
            let p = eval(&u);
            simplex.push((u, p));
        }
        let mut evals = n + 1;
        while evals < self.max_evals {
            simplex.sort_by(|a, b| a.1.better(&b.1));
            let spread = (0..n)
                .map(|j| {
                    let (lo, hi) = simplex.iter().fold((1.0f64, 0.0f64), |(lo, hi), s| {
                        (lo.min(s.0[j]), hi.max(s.0[j]))
                    });
                    hi - lo
                })
                .fold(0.0, f64::max);
            if spread < 1e-9 {
                break;
            }
            let centroid: Vec<f64> = (0..n)
                .map(|j| simplex[..n].iter().map(|s| s.0[j]).sum::<f64>() / n as f64)
                .collect();
            let worst = simplex[n].0.clone();
            let along = |t: f64| {
                clamp(
                    centroid
                        .iter()
                        .zip(&worst)
                        .map(|(c, w)| c + t * (c - w))
                        .collect(),
                )
            };
            let ur = along(1.0);
            let pr = eval(&ur);
            evals += 1;
            if pr.better(&simplex[0].1) == Ordering::Less {
                let ue = along(2.0);
                let pe = eval(&ue);
                evals += 1;
                simplex[n] = if pe.better(&pr) == Ordering::Less {
                    (ue, pe)
                } else {
                    (ur, pr)
                };
            } else if pr.better(&simplex[n - 1].1) == Ordering::Less {
                simplex[n] = (ur, pr);
            } else {
                let t = if pr.better(&simplex[n].1) == Ordering::Less {
                    0.5
                } else {
                    -0.5
                };
                let uc = along(t);
                let pc = eval(&uc);
                evals += 1;
                if pc.better(&simplex[n].1) == Ordering::Less
                    && (t < 0.0 || pc.better(&pr) != Ordering::Greater)
                {
                    simplex[n] = (uc, pc);
                } else {
                    // Shrink towards the best.
                    let best = simplex[0].0.clone();
                    for s in simplex.iter_mut().skip(1) {
                        let u: Vec<f64> =
                            s.0.iter()
                                .zip(&best)
                                .map(|(a, b)| b + 0.5 * (a - b))
                                .collect();
                        s.1 = eval(&u);
                        s.0 = u;
                        evals += 1;
                    }
                }
            }
        }
        simplex.sort_by(|a, b| a.1.better(&b.1));
        (simplex.swap_remove(0).1, evals)
    }
}

/// The worst predicted locked noise over `band`: `(ASD, f)`, the budget's total on 100
/// log-spaced points per decade (both edges included).
pub fn worst_locked_noise(
    lp: &crate::response::Loop,
    inputs: &crate::response::BudgetInputs,
    band: (f64, f64),
) -> (f64, f64) {
    let n = ((band.1 / band.0).log10() * 100.0).ceil().max(1.0) as usize;
    let f: Vec<f64> = (0..=n)
        .map(|i| band.0 * (band.1 / band.0).powf(i as f64 / n as f64))
        .collect();
    let b = crate::response::noise_budget(lp, inputs, &f);
    b.total
        .iter()
        .zip(&f)
        .fold((f64::NEG_INFINITY, band.0), |(w, wf), (&t, &fi)| {
            if t > w {
                (t, fi)
            } else {
                (w, wf)
            }
        })
}

/// Runs the tuner; `progress` is called once per evaluation (from any thread).
pub fn tune(p: &Problem, progress: &(dyn Fn() + Sync)) -> Result<Tuned> {
    if p.free.is_empty() {
        return Err(Error::input(
            "--free",
            "no key to tune (give --free KEY[=lo:hi])",
        ));
    }
    let before = p.evaluate(&p.free.iter().map(|f| f.start).collect::<Vec<_>>());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
    let starts: Vec<Vec<f64>> = (0..p.starts.max(1))
        .map(|i| {
            p.free
                .iter()
                .map(|f| {
                    let r: f64 = rng.random();
                    if i == 0 {
                        f.u_of(f.start)
                    } else {
                        r
                    }
                })
                .collect()
        })
        .collect();
    let runs: Vec<(Point, usize)> = starts
        .into_par_iter()
        .map(|u| p.nelder_mead(u, progress))
        .collect();
    let evaluations = runs.iter().map(|r| r.1).sum::<usize>() + 1;
    let per_start: Vec<Point> = runs.into_iter().map(|r| r.0).collect();
    let best = per_start
        .iter()
        .min_by(|a, b| a.better(b))
        .cloned()
        .expect("at least one start");
    Ok(Tuned {
        before,
        best,
        per_start,
        evaluations,
    })
}

/// The design text `text` with every free key set to its value in `values`, all else
/// (comments, layout) kept, then renamed to `name`.
pub fn tuned_text(
    text: &str,
    free: &[Free],
    values: &[f64],
    name: &str,
    description: &str,
) -> Result<String> {
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e| Error::failed(format!("design text is not TOML: {e}")))?;
    for (f, &v) in free.iter().zip(values) {
        let slot = find_value(doc.as_item_mut(), &f.key)
            .ok_or_else(|| Error::input(format!("--free {}", f.key), "not in the design file"))?;
        let decor = slot.decor().clone();
        *slot = toml_edit::Value::from(round_sig(v));
        *slot.decor_mut() = decor;
    }
    Ok(crate::design::overrides::renamed_text(
        &doc.to_string(),
        name,
        description,
    ))
}

/// `v` to 8 significant digits: short enough to read, close enough (1e-8) that a point on a
/// constraint boundary stays on its side.
pub fn round_sig(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.7e}").parse().unwrap_or(v)
}

fn find_value<'a>(item: &'a mut toml_edit::Item, key: &str) -> Option<&'a mut toml_edit::Value> {
    enum Cur<'a> {
        Item(&'a mut toml_edit::Item),
        Value(&'a mut toml_edit::Value),
    }
    let mut cur = Cur::Item(item);
    for part in key.split('.') {
        let (name, idx) = match part.split_once('[') {
            Some((n, r)) => (n, Some(r.strip_suffix(']')?.parse::<usize>().ok()?)),
            None => (part, None),
        };
        cur = match cur {
            Cur::Item(it) => match it {
                toml_edit::Item::Table(t) => Cur::Item(t.get_mut(name)?),
                toml_edit::Item::Value(toml_edit::Value::InlineTable(t)) => {
                    Cur::Value(t.get_mut(name)?)
                }
                _ => return None,
            },
            Cur::Value(toml_edit::Value::InlineTable(t)) => Cur::Value(t.get_mut(name)?),
            Cur::Value(_) => return None,
        };
        if let Some(i) = idx {
            cur = match cur {
                Cur::Item(toml_edit::Item::Value(toml_edit::Value::Array(a))) => {
                    Cur::Value(a.get_mut(i)?)
                }
                Cur::Value(toml_edit::Value::Array(a)) => Cur::Value(a.get_mut(i)?),
                _ => return None,
            };
        }
    }
    match cur {
        Cur::Item(toml_edit::Item::Value(v)) => Some(v),
        Cur::Value(v) => Some(v),
        _ => None,
    }
}
