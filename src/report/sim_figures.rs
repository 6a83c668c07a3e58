//! The simulation figures of the reproduction: ASD (paper Figure 4), Doppler pulling,
//! table2 growth and the lock transient.

use super::fmt_num;
use super::freq::FreqResults;
use super::metrics::*;
use super::page::Figure;
use super::runs::*;
use crate::plot::{self, Color, Legend, Panel, Series, Style};
use crate::Result;

/// Figure 5: measured ASDs with the noise budget.
pub fn asd_figure(
    sp: &Spectra,
    fr: &FreqResults,
    dop_asd: Option<(Vec<f64>, Vec<f64>)>,
) -> Result<Figure> {
    let fmin = sp.f.first().copied().unwrap_or(1e-3);
    let fmax = sp.f.last().copied().unwrap_or(5e4);
    let fb = crate::response::grid::logspace(fmin, fmax, 60);
    let has_dop = dop_asd.is_some();
    let b = fr.budget(&fb, dop_asd);
    let shot: Vec<f64> = b
        .curve("master_shot")
        .iter()
        .zip(b.curve("repeater_shot"))
        .map(|(a, c)| a.hypot(*c))
        .collect();
    // Where the two hifi runs leave a gap (a short fast run: its first usable bin is far
    // above the slow run's last), the lines break there instead of bridging it.
    let j = sp.f.partition_point(|&f| f < sp.stitch_hz);
    let gap = j > 0 && j + 1 < sp.f.len() && sp.f[j] - sp.f[j - 1] > 1.5 * (sp.f[j + 1] - sp.f[j]);
    let broken = |v: &[f64]| -> Vec<f64> {
        let mut out = v.to_vec();
        if gap {
            out.insert(j, f64::NAN);
        }
        out
    };
    let (hf, free, locked) = (broken(&sp.f), broken(&sp.free), broken(&sp.locked));
    let mut p = Panel::loglog("Frequency [Hz]", "Frequency noise ASD [Hz/√Hz]")
        .series(Series::line("free-running (sim)", &hf, &free).color(Color::GREY))
        .series(Series::line("locked, high-fidelity (sim)", &hf, &locked).color(Color::BLUE))
        .series(
            Series::line("locked, economized (sim)", &sp.econ_f, &sp.econ_locked)
                .color(Color::SKY_BLUE),
        )
        // The budget total equals the gain limit wherever the master laser dominates:
        // drawn first, wide and light, so the dashed gain limit on top leaves it visible.
        .series(
            Series::line("budget total", &fb, &b.total)
                .color(Color::rgb(150, 215, 190))
                .width(6),
        )
        .series(
            Series::line(
                "gain limit |1/(1+L)| ASD_free",
                &fb,
                b.curve("master_laser"),
            )
            .color(Color::BLACK)
            .dashed(),
        )
        .series(
            Series::line("repeater residual", &fb, b.curve("repeater_residual"))
                .color(Color::VERMILLION)
                .dashed(),
        )
        .series(
            Series::line("shot noise (both)", &fb, &shot)
                .color(Color::PURPLE)
                .dotted(),
        );
    if has_dop {
        p = p.series(
            Series::line("Doppler pulling |G/(1+L)| ASD_Dop", &fb, &b.doppler)
                .color(Color::ORANGE)
                .dashed(),
        );
    }
    p = p.hline(100.0, Style::new().color(Color::LIGHT_GREY), "100 Hz/√Hz");
    let fig = plot::Figure::new("Laser frequency noise (paper Fig. 5)")
        .size(1100, 650)
        .panel(p);
    super::figure(
        "asd",
        format!(
            "Measured ASDs of the locked and free-running master laser (same seed) against the noise budget. {}.{}",
            sp.settings,
            if has_dop { " Doppler pulling: the round-trip Doppler's ASD (Welch, 65536-sample segments) through |G/(1+L)|." } else { " Doppler pulling curve not available in this build (no Doppler data)." }
        ),
        &fig,
    )
}

/// Figure 4: the economized pulling time series (locked vs free-running), with the
/// round-trip Doppler below.
pub fn pulling_figure(s: &SimResults) -> Result<Figure> {
    let r = &s.econ;
    let n = r.data[0].len();
    // Without the decimator's start-up transient.
    let i0 = r.t.partition_point(|&t| t < r.valid_from_s()).min(n);
    let t: Vec<f64> = (i0..n).map(|i| r.time(i)).collect();
    let mhz = |x: &[f64]| {
        x[i0.min(x.len())..]
            .iter()
            .map(|v| v * 1e-6)
            .collect::<Vec<_>>()
    };
    let m = mhz(r.channel("master").unwrap_or(&[]));
    let f = mhz(r.channel("master_free").unwrap_or(&[]));
    let d = mhz(r.channel("doppler").unwrap_or(&[]));
    let top = Panel::linear("Time [s]", "Master laser [MHz]")
        .series(Series::line("free-running", &t, &f).color(Color::GREY))
        .series(Series::line("arm-locked", &t, &m).color(Color::BLUE));
    // The paper's zoom on the lock transient: the first tenth of the run (at least the
    // first 300 s).
    let t_end = t.first().copied().unwrap_or(0.0) + (0.1 * r.simulated_s()).max(300.0);
    let nz = t.partition_point(|&x| x <= t_end);
    let zoom = Panel::linear("Time [s]", "Master laser [MHz]")
        .title("zoom: the lock transient")
        .series(Series::line("free-running", &t[..nz], &f[..nz.min(f.len())]).color(Color::GREY))
        .series(Series::line("arm-locked", &t[..nz], &m[..nz.min(m.len())]).color(Color::BLUE))
        .legend(Legend::Hidden);
    // One trace, named by its axis: no legend, so the panel keeps the full width.
    let bottom = Panel::linear("Time [s]", "Round-trip Doppler 2D(t) [MHz]")
        .series(Series::line("round-trip Doppler 2D(t)", &t, &d).color(Color::ORANGE))
        .legend(Legend::Hidden);
    let fig = plot::Figure::new(format!(
        "Doppler pulling, economized model, {} s (paper Fig. 4)",
        fmt_num(r.simulated_s())
    ))
    .size(1100, 750)
    .grid(2, 3)
    .heights(&[2.0, 1.0])
    .panel_at(top, 0, 0, 1, 2)
    .panel_at(zoom, 0, 2, 1, 1)
    .panel_at(bottom, 1, 0, 1, 2);
    super::figure(
        "pulling",
        format!(
            "Master laser frequency, free-running and arm-locked (same seed), economized model at {} Hz saved at {} Hz; Doppler: {}.",
            fmt_num(r.sample_rate_hz),
            fmt_num(r.saved_rate_hz),
            r.doppler
        ),
        &fig,
    )
}

/// The `table2` instability figure: |master| against the predicted e-folding envelope.
pub fn table2_figure(s: &SimResults, fr: &FreqResults, g: &Growth) -> Result<Figure> {
    let r = &s.table2;
    let m = r.channel("master").unwrap_or(&[]);
    // Without the decimator's start-up transient.
    let i0 = r.t.partition_point(|&t| t < r.valid_from_s()).min(m.len());
    let m = &m[i0..];
    let t: Vec<f64> = (i0..i0 + m.len()).map(|i| r.time(i)).collect();
    let a: Vec<f64> = m.iter().map(|v| v.abs()).collect();
    let (te, e) = envelope(
        r,
        if g.f_predicted_hz > 0.0 {
            1.0 / g.f_predicted_hz
        } else {
            600.0
        },
    );
    // Anchor the predicted envelope on the last full envelope window.
    let mut p = Panel::semilogx("Time [s]", "|master laser| [Hz]")
        .x(crate::plot::Axis::linear("Time [s]"))
        .y(crate::plot::Axis::log("|master laser frequency| [Hz]"))
        .series(Series::line("|master| (table2, economized)", &t, &a).color(Color::BLUE));
    if let (Some(&t1), Some(&e1)) = (te.last(), e.last()) {
        if g.efold_predicted_s.is_finite() {
            let env: Vec<f64> = t
                .iter()
                .map(|&x| e1 * ((x - t1) / g.efold_predicted_s).exp())
                .collect();
            p = p.series(
                Series::line(
                    format!(
                        "predicted envelope, e-folding {} s",
                        fmt_num(g.efold_predicted_s)
                    ),
                    &t,
                    &env,
                )
                .color(Color::VERMILLION)
                .dashed(),
            );
        }
    }
    p = p.hline(
        r_guard(fr),
        Style::new().color(Color::RED).dotted(),
        "guard rail",
    );
    let fig = plot::Figure::new("The literal Table II design is unstable")
        .size(900, 520)
        .panel(p);
    super::figure(
        "table2",
        format!(
            "Economized run of table2 (stage 1 pole 70 mHz as printed; no Doppler, so the growth starts from the noise): the master frequency grows {} until {} at {} s. Measured e-folding (fit over the last half) {} s; predicted from the closed-loop poles {} s at {} mHz.",
            if g.diverged { "and hits the guard rail" } else { "without reaching the guard rail" },
            if g.diverged { "the run stops" } else { "the end of the run" },
            fmt_num(g.stopped_s),
            fmt_num(g.efold_measured_s),
            fmt_num(g.efold_predicted_s),
            fmt_num(g.f_predicted_hz * 1e3)
        ),
        &fig,
    )
}

pub(super) fn r_guard(fr: &FreqResults) -> f64 {
    fr.table2.sim.guard_hz
}

/// The lock transient against the time of lock.
pub fn lock_figure(s: &SimResults) -> Result<Figure> {
    let (t, v): (Vec<f64>, Vec<f64>) = s.lock_ensemble.iter().map(|(a, b)| (*a, b * 1e-6)).unzip();
    let p = Panel::linear(
        "Lock time within the Doppler data [s]",
        "Lock transient [MHz]",
    )
    .series(Series::line("", &t, &v).color(Color::BLUE))
    .series(Series::points("economized runs", &t, &v).color(Color::BLUE));
    let fig = plot::Figure::new("Lock transient against the time of lock")
        .size(900, 450)
        .panel(p);
    super::figure(
        "lock-transient",
        format!(
            "{} economized runs of {} s each, locking at different times across one orbit; transient = largest |locked - free-running| after lock.",
            s.lock_ensemble.len(),
            fmt_num(s.plan.lock_run_s)
        ),
        &fig,
    )
}
