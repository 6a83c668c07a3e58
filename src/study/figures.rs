//! Figures of a sweep's trade, on the plot layer: for one varied key, curves of the main
//! metrics against it (`trade.svg/png`, unstable points marked); for two, a map per metric
//! (`map-<metric>.svg/png`: each point coloured by its value in six classes, unstable
//! points crossed out). Sweeps of more keys get no figures.

use super::metrics::Status;
use super::sweep::{Row, SweepResult};
use crate::plot::{Axis, Color, Figure, Marker, Panel, Series, Style, PALETTE};
use crate::Result;
use std::path::{Path, PathBuf};

/// The metrics drawn: (name, label, log axis).
const DRAWN: [(&str, &str, bool); 8] = [
    ("lower_ugf_hz", "Lower UGF [Hz]", true),
    ("lower_pm_deg", "PM at lower UGF [deg]", false),
    ("min_pm_deg", "Smallest PM [deg]", false),
    ("upper_ugf_hz", "Upper UGF [Hz]", true),
    ("min_suppression_db", "Min suppression in band [dB]", false),
    ("max_enhancement_db", "Max noise enhancement [dB]", false),
    ("pulling_hz", "Doppler pulling [Hz]", true),
    ("crossings", "Unity-gain crossings", false),
];

fn metric(r: &Row, name: &str) -> f64 {
    let names = super::metrics::Metrics::NAMES;
    names
        .iter()
        .position(|n| *n == name)
        .and_then(|i| r.metrics.values()[i])
        .unwrap_or(f64::NAN)
}

fn bad(r: &Row) -> bool {
    r.metrics.status != Status::Ok
}

/// Saves the sweep's figures into `out`; returns the files (none for 3+ keys).
pub fn save(r: &SweepResult, out: &Path) -> Result<Vec<PathBuf>> {
    match r.header.grid.axes.len() {
        1 => trade_1d(r).save(out, "trade"),
        2 => {
            let mut files = Vec::new();
            for (name, label, log) in DRAWN {
                if r.rows.iter().all(|row| !metric(row, name).is_finite()) {
                    continue;
                }
                files.extend(map_2d(r, name, label, log).save(out, &format!("map-{name}"))?);
            }
            Ok(files)
        }
        _ => Ok(Vec::new()),
    }
}

/// Curves of each metric against the one varied key.
pub fn trade_1d(r: &SweepResult) -> Figure {
    let a = &r.header.grid.axes[0];
    let xlab = a.key.clone();
    let xs: Vec<f64> = r.rows.iter().map(|row| row.values[0]).collect();
    let mut fig = Figure::new(format!("{}: trade against {}", r.header.design, a.key))
        .size(900, 1600)
        .share_x();
    for (name, label, log) in DRAWN {
        let ys: Vec<f64> = r.rows.iter().map(|row| metric(row, name)).collect();
        if ys.iter().all(|y| !y.is_finite()) {
            continue;
        }
        let x_axis = if a.log {
            Axis::log(xlab.clone())
        } else {
            Axis::linear(xlab.clone())
        };
        let y_axis = if log {
            Axis::log(label)
        } else {
            Axis::linear(label)
        };
        let mut p =
            Panel::new(x_axis, y_axis).series(Series::line(name, &xs, &ys).color(PALETTE[0]));
        let (ux, uy): (Vec<f64>, Vec<f64>) = r
            .rows
            .iter()
            .zip(&ys)
            .filter(|(row, y)| bad(row) && y.is_finite())
            .map(|(row, y)| (row.values[0], *y))
            .unzip();
        if !ux.is_empty() {
            p = p.series(Series::points("not stable", &ux, &uy).color(Color::RED));
        }
        fig = fig.panel(p);
    }
    fig
}

/// A map of one metric over the two varied keys.
pub fn map_2d(r: &SweepResult, name: &str, label: &str, log: bool) -> Figure {
    let (a, b) = (&r.header.grid.axes[0], &r.header.grid.axes[1]);
    let vals: Vec<f64> = r.rows.iter().map(|row| metric(row, name)).collect();
    let finite: Vec<f64> = vals
        .iter()
        .copied()
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .collect();
    let tr = |v: f64| if log { v.log10() } else { v };
    let lo = finite.iter().copied().map(tr).fold(f64::INFINITY, f64::min);
    let hi = finite
        .iter()
        .copied()
        .map(tr)
        .fold(f64::NEG_INFINITY, f64::max);
    const CLASSES: usize = 6;
    let ax = |k: &super::grid::Axis| {
        if k.log {
            Axis::log(k.key.clone())
        } else {
            Axis::linear(k.key.clone())
        }
    };
    let mut p = Panel::new(ax(a), ax(b)).title(label);
    for c in 0..CLASSES {
        let (c0, c1) = (
            lo + (hi - lo) * c as f64 / CLASSES as f64,
            lo + (hi - lo) * (c + 1) as f64 / CLASSES as f64,
        );
        let (xs, ys): (Vec<f64>, Vec<f64>) = r
            .rows
            .iter()
            .zip(&vals)
            .filter(|(_, v)| {
                v.is_finite() && (!log || **v > 0.0) && {
                    let t = tr(**v);
                    t >= c0 && (t < c1 || (c == CLASSES - 1 && t <= c1))
                }
            })
            .map(|(row, _)| (row.values[0], row.values[1]))
            .unzip();
        if xs.is_empty() {
            continue;
        }
        let un = |t: f64| if log { 10f64.powf(t) } else { t };
        let lab = format!("{:.3e} .. {:.3e}", un(c0), un(c1));
        p = p.series(Series::points(lab, &xs, &ys).color(PALETTE[c % PALETTE.len()]));
    }
    for row in r.rows.iter().filter(|row| bad(row)) {
        p = p.marker(
            row.values[0],
            row.values[1],
            Marker::Cross,
            Style::new().color(Color::RED),
            "",
        );
    }
    Figure::new(format!("{}: {label} (x: not stable)", r.header.design))
        .size(900, 700)
        .panel(p)
}
