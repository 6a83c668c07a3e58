//! Renders one figure of each kind into a folder (default `target/plot-gallery`), to look at.
//!
//! `cargo run --release --example plot_gallery [DIR]`

use armlock::plot::{Axis, Color, Figure, Legend, Marker, Panel, Series, Style};
use num_complex::Complex64;

fn main() -> armlock::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/plot-gallery".into());
    let f: Vec<f64> = (0..2000)
        .map(|i| 10f64.powf(-4.0 + 6.0 * i as f64 / 1999.0))
        .collect();
    let tau = 0.1;
    // A toy loop: L = g/(s) * exp(-s tau), for Bode/Nyquist shapes.
    let l: Vec<Complex64> = f
        .iter()
        .map(|&f| {
            let s = Complex64::new(0.0, std::f64::consts::TAU * f);
            2.0 / s * (-s * tau).exp() * (1.0 + 1.0 / (s * 50.0))
        })
        .collect();
    let mag: Vec<f64> = l.iter().map(|z| z.norm()).collect();
    let ph: Vec<f64> = l.iter().map(|z| z.arg().to_degrees()).collect();

    // 1. Bode: two stacked panels.
    let bode = Figure::new("Open-loop gain L(f)")
        .heights(&[1.0, 1.0])
        .panel(
            Panel::loglog("", "|L|")
                .series(Series::line("|L|", &f, &mag))
                .hline(1.0, Style::new().dashed().color(Color::GREY), "unity"),
        )
        .panel(
            Panel::new(Axis::log("Frequency [Hz]"), Axis::degrees("Phase [deg]"))
                .series(Series::phase("arg L", &f, &ph))
                .legend(Legend::Hidden),
        );
    bode.save(&dir, "bode")?;

    // 2. Nyquist with the noise-enhancement circle, and a zoom.
    let re: Vec<f64> = l.iter().map(|z| z.re).collect();
    let im: Vec<f64> = l.iter().map(|z| z.im).collect();
    let nyq = |title: &str, r: f64| {
        Panel::new(
            Axis::linear("Re L").range(-1.0 - r, -1.0 + r),
            Axis::linear("Im L"),
        )
        .title(title)
        .equal_aspect()
        .series(Series::line("L(j2πf)", &re, &im))
        .circle(
            -1.0,
            0.0,
            1.0,
            Style::new().color(Color::RED).width(1),
            "|1+L| = 1",
        )
        .marker(-1.0, 0.0, Marker::Cross, Style::new(), "−1")
        .text(-1.0, 0.0, "critical point")
    };
    let nyquist = Figure::new("Nyquist")
        .size(1200, 600)
        .grid(1, 2)
        .panel(nyq("full", 3.0))
        .panel(nyq("zoom", 0.3).legend(Legend::Hidden));
    nyquist.save(&dir, "nyquist")?;

    // 3. ASD with traces and a band.
    let asd1: Vec<f64> = f
        .iter()
        .map(|f| 30.0 * (1.0 + (1e-2 / f).powi(2)).sqrt())
        .collect();
    let asd2: Vec<f64> = f.iter().map(|f| 0.3 * (1.0 + (1e-1 / f).powi(1))).collect();
    let lo: Vec<f64> = asd2.iter().map(|a| a * 0.7).collect();
    let hi: Vec<f64> = asd2.iter().map(|a| a * 1.4).collect();
    let asd = Figure::new("Frequency noise").panel(
        Panel::loglog("Frequency [Hz]", "ASD [Hz/√Hz]")
            .series(Series::line("free-running", &f, &asd1))
            .series(Series::line("arm-locked", &f, &asd2).with_band(&lo, &hi))
            .series(
                Series::line("model", &f, &asd2)
                    .dashed()
                    .color(Color::BLACK),
            )
            .vline(1.0 / tau, Style::new().dotted(), "1/τ"),
    );
    asd.save(&dir, "asd")?;
    // Rendering cost of a typical figure (SVG, and the 4x supersampled PNG).
    let t0 = std::time::Instant::now();
    let n_svg = asd.to_svg_string()?.len();
    let t1 = std::time::Instant::now();
    let n_png = asd.to_png_bytes()?.len();
    let t2 = std::time::Instant::now();
    println!(
        "ASD figure: SVG {n_svg} bytes in {:.1} ms, PNG {n_png} bytes in {:.1} ms",
        (t1 - t0).as_secs_f64() * 1e3,
        (t2 - t1).as_secs_f64() * 1e3
    );

    // 4. Noise budget: many traces, legend outside.
    // Many traces: no corner is free, the legend goes outside by itself.
    let mut nb = Panel::loglog("Frequency [Hz]", "ASD [Hz/√Hz]");
    let names = [
        "laser",
        "clock",
        "USO",
        "shot noise",
        "spacecraft",
        "Doppler error",
        "ADC",
        "total",
    ];
    let mut total = vec![0.0; f.len()];
    for (k, name) in names.iter().enumerate().take(7) {
        let a: Vec<f64> = f
            .iter()
            .map(|f| 10f64.powi(k as i32 - 3) * f.powf(k as f64 * 0.3 - 1.0))
            .collect();
        for (t, a) in total.iter_mut().zip(&a) {
            *t += a * a;
        }
        nb = nb.series(Series::line(*name, &f, &a));
    }
    let total: Vec<f64> = total.iter().map(|v| v.sqrt()).collect();
    nb = nb.series(
        Series::line(names[7], &f, &total)
            .width(3)
            .color(Color::BLACK),
    );
    Figure::new("Noise budget").panel(nb).save(&dir, "budget")?;

    // 5. Long time series with a residual panel below.
    let n = 1_000_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let y: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, t)| (t * 0.05).sin() * 1e3 + ((i * 7919) % 1000) as f64 * 0.2)
        .collect();
    let r: Vec<f64> = y.iter().map(|v| v * 1e-3).collect();
    let ts = Figure::new("Doppler")
        .heights(&[3.0, 1.0])
        .share_x()
        .panel(Panel::linear("", "f [Hz]").series(Series::line("one-way", &t, &y)))
        .panel(Panel::linear("Time [s]", "resid [Hz]").series(Series::step(
            "residual",
            &t[..2000],
            &r[..2000],
        )));
    ts.save(&dir, "timeseries")?;

    // 6. Measurements joined by a line, segments at every angle (all drawn equally wide).
    let lt: Vec<f64> = (0..12).map(|i| i as f64 * 470.0).collect();
    let lv: Vec<f64> = [
        169.0, 152.0, 133.0, 79.0, 45.0, 181.0, 275.0, 252.0, 131.0, 40.0, 142.0, 179.0,
    ]
    .to_vec();
    Figure::new("Lock transient")
        .size(900, 450)
        .panel(
            Panel::linear("Lock time [s]", "Transient [MHz]")
                .series(Series::line("", &lt, &lv).color(Color::BLUE))
                .series(Series::points("runs", &lt, &lv).color(Color::BLUE)),
        )
        .save(&dir, "lines")?;
    let svg = ts.to_svg_string()?;
    println!("time series SVG of {n} points: {} bytes", svg.len());
    println!("wrote figures to {dir}");
    Ok(())
}
