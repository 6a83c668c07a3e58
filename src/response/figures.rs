//! The analysis figures (drawn with [`crate::plot`]): Bode, Nyquist (with a zoom) and the
//! noise budget.

use super::budget::NoiseBudget;
use super::roots::brent_root;
use super::{db, Loop};
use crate::plot::{Axis, Color, Figure, Legend, Marker, Panel, Series, Style};

/// Unity-gain crossings `|L| = 1` of `lp` bracketed on `grid` and refined in `ln f`.
fn unity_crossings(lp: &Loop, grid: &[f64]) -> Vec<f64> {
    let g = |f: f64| lp.open_loop(f).norm().ln();
    let mut out = Vec::new();
    for w in grid.windows(2) {
        let (a, b) = (g(w[0]), g(w[1]));
        if a.is_finite() && b.is_finite() && (a > 0.0) != (b > 0.0) {
            let u = brent_root(|u| g(u.exp()), w[0].ln(), w[1].ln(), 1e-12);
            out.push(u.exp());
        }
    }
    out
}

/// A frequency for a legend: "1.23 mHz", "45.6 Hz".
fn hz(f: f64) -> String {
    let (v, unit) = if f < 1.0 {
        (f * 1e3, "mHz")
    } else if f < 1e3 {
        (f, "Hz")
    } else {
        (f * 1e-3, "kHz")
    };
    format!("{v:.3} {unit}")
}

/// Bode plot: `|L|` and `|1/(1+L)|` in dB over log frequency, and their phases in degrees
/// (lines broken at the ±180 deg wraps, ticks at multiples of 90 deg), with the lower and
/// upper unity-gain frequencies marked on both panels; `econ` adds the economized open
/// loop (dashed) on its own grid.
pub fn bode_figure(lp: &Loop, grid: &[f64], econ: Option<(&Loop, &[f64])>, title: &str) -> Figure {
    let pts = lp.bode(grid);
    let l_db: Vec<f64> = pts.iter().map(|p| db(p.l.norm())).collect();
    let cl_db: Vec<f64> = pts.iter().map(|p| db(p.closed.norm())).collect();
    let l_deg: Vec<f64> = pts.iter().map(|p| p.l.arg().to_degrees()).collect();
    let cl_deg: Vec<f64> = pts.iter().map(|p| p.closed.arg().to_degrees()).collect();
    let mut mag = Panel::new(
        Axis::log("Frequency [Hz]"),
        Axis::linear("Magnitude [dB]").range(-120.0, 80.0),
    )
    .series(Series::line("open loop |L|, L = G T_arm", grid, &l_db).color(Color::BLUE))
    .series(Series::line("closed loop |1/(1+L)|", grid, &cl_db).color(Color::VERMILLION))
    .hline(0.0, Style::new().dotted().color(Color::GREY), "");
    let mut phase = Panel::new(
        Axis::log("Frequency [Hz]"),
        Axis::degrees("Phase [deg]").range(-180.0, 180.0),
    )
    .series(Series::phase("arg L", grid, &l_deg).color(Color::BLUE))
    .series(Series::phase("arg 1/(1+L)", grid, &cl_deg).color(Color::VERMILLION))
    .legend(Legend::Hidden);
    if let Some((le, g)) = econ {
        let e: Vec<f64> = g.iter().map(|&f| db(le.open_loop(f).norm())).collect();
        let ep: Vec<f64> = g
            .iter()
            .map(|&f| le.open_loop(f).arg().to_degrees())
            .collect();
        mag = mag.series(
            Series::line("economized |L|", g, &e)
                .color(Color::GREEN)
                .dashed(),
        );
        phase = phase.series(
            Series::phase("economized arg L", g, &ep)
                .color(Color::GREEN)
                .dashed(),
        );
    }
    let ugf = unity_crossings(lp, grid);
    let ends: Vec<(f64, Marker, &str)> = match (ugf.first(), ugf.last()) {
        (Some(&a), Some(&b)) if ugf.len() > 1 => {
            vec![(a, Marker::Circle, "lower"), (b, Marker::Square, "upper")]
        }
        (Some(&a), _) => vec![(a, Marker::Circle, "")],
        _ => Vec::new(),
    };
    for (f, m, which) in ends {
        let st = Style::new().color(Color::BLACK);
        let label = if which.is_empty() {
            format!("UGF {}", hz(f))
        } else {
            format!("{which} UGF {}", hz(f))
        };
        mag = mag.marker(f, 0.0, m, st, label);
        phase = phase.marker(f, lp.open_loop(f).arg().to_degrees(), m, st, "");
    }
    Figure::new(title)
        .size(1000, 750)
        .heights(&[1.4, 1.0])
        .panel(mag)
        .panel(phase)
}

/// Nyquist plot: the locus of `L` (positive frequencies solid, negative dashed), the unit
/// circle around -1 (inside it `|1/(1+L)| > 1`: noise enhancement), and a zoom of the
/// low-gain region around the origin and -1 (cf. the paper's Figure 2).
pub fn nyquist_figure(lp: &Loop, grid: &[f64], title: &str) -> Figure {
    let l: Vec<_> = grid.iter().map(|&f| lp.open_loop(f)).collect();
    let clip = |r: f64| -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut re = Vec::with_capacity(l.len());
        let mut im = Vec::with_capacity(l.len());
        let mut imn = Vec::with_capacity(l.len());
        for z in &l {
            if z.norm() <= r {
                re.push(z.re);
                im.push(z.im);
                imn.push(-z.im);
            } else {
                re.push(f64::NAN);
                im.push(f64::NAN);
                imn.push(f64::NAN);
            }
        }
        (re, im, imn)
    };
    let panel = |r: f64, x: (f64, f64), y: (f64, f64), sub: &str| {
        let (re, im, imn) = clip(r);
        Panel::new(
            Axis::linear("Re L").range(x.0, x.1),
            Axis::linear("Im L").range(y.0, y.1),
        )
        .title(sub)
        .equal_aspect()
        .series(Series::line("L(i 2π f), f > 0", &re, &im).color(Color::BLUE))
        .series(
            Series::line("f < 0", &re, &imn)
                .color(Color::SKY_BLUE)
                .dashed(),
        )
        .circle(-1.0, 0.0, 1.0, Style::new().color(Color::RED), "|1+L| = 1")
        .marker(
            -1.0,
            0.0,
            Marker::Cross,
            Style::new().color(Color::RED),
            "-1",
        )
        .legend(if r > 10.0 {
            Legend::Auto
        } else {
            Legend::Hidden
        })
    };
    Figure::new(title)
        .size(1400, 700)
        .grid(1, 2)
        .panel(panel(
            30.0,
            (-12.0, 12.0),
            (-12.0, 12.0),
            "|L| ≤ 30; noise is enhanced inside |1+L| = 1",
        ))
        .panel(panel(
            5.0,
            (-2.5, 1.5),
            (-2.0, 2.0),
            "zoom: low gain, around -1 and 0",
        ))
}

/// The noise budget, log-log in Hz/√Hz.
pub fn budget_figure(b: &NoiseBudget, title: &str) -> Figure {
    let mut p = Panel::loglog("Frequency [Hz]", "Frequency noise ASD [Hz/√Hz]");
    // Every source's terms by their registered labels: references grey, the others in
    // palette order (purple and black stay for the Doppler and the total).
    let palette = [
        Color::BLUE,
        Color::VERMILLION,
        Color::GREEN,
        Color::ORANGE,
        Color::SKY_BLUE,
    ];
    let mut k = 0;
    for c in &b.curves {
        let color = if c.reference {
            Color::GREY
        } else {
            k += 1;
            palette[(k - 1) % palette.len()]
        };
        let s = Series::line(c.label, &b.f, &c.asd).color(color);
        p = p.series(if c.dashed { s.dashed() } else { s });
    }
    if !b.doppler.is_empty() {
        p = p.series(Series::line("Doppler pulling", &b.f, &b.doppler).color(Color::PURPLE));
    }
    p = p
        .series(Series::line("total (RSS)", &b.f, &b.total).color(Color::BLACK))
        .y_range(1e-6, 1e10);
    Figure::new(title).size(1000, 700).panel(p)
}
