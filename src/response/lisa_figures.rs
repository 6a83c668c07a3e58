//! `armlock analyze`'s figures for two-arm designs: the open and closed loop against the
//! design's amplification limit, and the eq. 34 budget against its `[requirements]` curves,
//! in the one plot style (src/plot/).

use super::lisa::{mdal_budget, MdalNoise};
use crate::plot::{Color, Figure, Legend, Panel, Series, Style};
use crate::requirements::Requirements;
use crate::sensor::TwoArmLoop;
use crate::Result;

/// `n` points from `lo` to `hi`, log spaced.
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// `|L|` and `|1/(1+L)|` on a log grid (the nulls are sampled, not resolved: the scan's
/// numbers are in `summary.json`), with unity and the design's amplification limit drawn.
pub fn loop_figure(lp: &TwoArmLoop, req: &Requirements, title: &str) -> Figure {
    let f = log_grid(1e-7, 1e5, 20000);
    let l: Vec<_> = f.iter().map(|&x| lp.open_loop(x)).collect();
    let lm: Vec<f64> = l.iter().map(|z| z.norm().max(1e-12)).collect();
    let cm: Vec<f64> = l.iter().map(|z| (1.0 / (1.0 + z)).norm()).collect();
    let mut cl = Panel::loglog("Frequency [Hz]", "|1/(1+L)|")
        .series(Series::line("|1/(1+L)|", &f, &cm).color(Color::VERMILLION));
    if let Some(a) = req.max_noise_amplification {
        cl = cl.hline(
            a,
            Style::new().dashed().color(Color::BLACK),
            format!("requirement: max amplification {a}"),
        );
    }
    Figure::new(title)
        .panel(
            Panel::loglog("Frequency [Hz]", "|L|")
                .series(Series::line("|L|", &f, &lm).color(Color::BLUE))
                .hline(1.0, Style::new().dashed().color(Color::GREY), "")
                .legend(Legend::Hidden),
        )
        .panel(cl.y_range(1e-6, 20.0).legend(Legend::Auto))
}

/// The eq. 34 budget (LISA.md section 4's levels) from 1e-4 Hz to 10 Hz, each source and the
/// total, with every `[requirements]` curve over its band (dashed).
pub fn budget_figure(lp: &TwoArmLoop, req: &Requirements, title: &str) -> Result<Figure> {
    let n = MdalNoise::default();
    let f = log_grid(1e-4, 10.0, 700);
    let b: Vec<_> = f.iter().map(|&x| mdal_budget(lp, &n, x)).collect();
    let col = |g: &dyn Fn(&super::lisa::BudgetPoint) -> f64| -> Vec<f64> {
        b.iter().map(|p| g(p).max(1e-12)).collect()
    };
    let mut p = Panel::loglog("Frequency [Hz]", "Frequency noise ASD [Hz/√Hz]")
        .series(Series::line("total", &f, col(&|p| p.total)).color(Color::BLACK))
        .series(Series::line("laser", &f, col(&|p| p.laser)).color(Color::BLUE))
        .series(Series::line("shot", &f, col(&|p| p.shot)).color(Color::GREEN))
        .series(Series::line("clock", &f, col(&|p| p.clock)).color(Color::ORANGE))
        .series(Series::line("motion", &f, col(&|p| p.motion)).color(Color::GREY));
    let colors = [Color::VERMILLION, Color::PURPLE, Color::BLUE, Color::GREEN];
    for (i, c) in req.curves.iter().enumerate() {
        let r = c.resolve(&format!("requirements.curves[{i}]"))?;
        let fc: Vec<f64> = f
            .iter()
            .copied()
            .filter(|&x| x >= r.band_hz[0] && x <= r.band_hz[1])
            .collect();
        let v: Vec<f64> = fc.iter().map(|&x| r.at(x)).collect();
        p = p.series(
            Series::line(format!("requirement: {}", r.name), &fc, &v)
                .color(colors[i % colors.len()])
                .dashed(),
        );
    }
    Ok(Figure::new(title)
        .size(1100, 700)
        .panel(p.legend(Legend::Outside)))
}

/// Both figures, `(file stem, figure)`.
pub fn two_arm_figures(
    lp: &TwoArmLoop,
    req: &Requirements,
    name: &str,
) -> Result<Vec<(&'static str, Figure)>> {
    Ok(vec![
        (
            "loop",
            loop_figure(
                lp,
                req,
                &format!("{name}: |L| and |1/(1+L)| (nulls sampled)"),
            ),
        ),
        (
            "budget",
            budget_figure(
                lp,
                req,
                &format!("{name}: eq. 34 locked-noise budget against the requirements"),
            )?,
        ),
    ])
}
