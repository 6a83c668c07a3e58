//! Figures a referee would accept: every axis has at least three labelled ticks, legends do
//! not cover data, phase panels are lines on 90-degree ticks, Bode plots mark the UGFs, wide
//! strokes are equally wide at every angle; and the automated check, run over every figure
//! the library makes, finds nothing.

use crate::common::plot::polylines;

use armlock::design::Design;
use armlock::lti::Lti;
use armlock::plot::{
    check, Axis, Color, Figure, Item, Legend, Marker, Panel, Problem, Scale, Series, Style,
};
use armlock::response::analysis::{analyze_design, delayed_loop, econ_loop};
use armlock::response::figures::{bode_figure, budget_figure, nyquist_figure};
use armlock::response::{frequency_grid, Arm, Loop, MarginSettings};
use num_complex::Complex64;

/// A small deterministic generator (xorshift64*), uniform in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The labelled tick values inside the range of axis `y` (or x) of panel 0, and their labels.
fn labels(fig: &Figure, y: bool) -> Vec<(f64, String)> {
    let f = &fig.frames().unwrap()[0];
    let (ticks, r) = if y {
        (&f.y_ticks, f.y_range)
    } else {
        (&f.x_ticks, f.x_range)
    };
    ticks
        .iter()
        .filter_map(|t| Some((t.value, t.label.clone()?)))
        .filter(|(v, _)| {
            let (lo, hi) = r;
            let eps = 1e-9 * (hi - lo).abs().max(hi.abs().max(lo.abs()) * 1e-9);
            *v >= lo - eps && *v <= hi + eps
        })
        .collect()
}

fn panel_with_y(axis: Axis, lo: f64, hi: f64, height: u32) -> Figure {
    Figure::new("").size(700, height).panel(
        Panel::new(Axis::linear("x"), axis.range(lo, hi)).series(Series::line(
            "",
            [0.0, 1.0],
            [lo, hi],
        )),
    )
}

#[test]
fn every_finite_range_gets_three_distinct_labelled_ticks() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for i in 0..600 {
        // Centres from -1e9 to 1e9 (and 0), spans from 1e-9 to 1e9 relative to the centre's
        // scale, panel heights from a short strip to a tall panel.
        let mag = 10f64.powf(-9.0 + 18.0 * rng.next());
        let centre = if i % 5 == 0 {
            0.0
        } else {
            (rng.next() - 0.5) * 2.0 * 10f64.powf(-6.0 + 15.0 * rng.next())
        };
        let span = mag.max(centre.abs() * 1e-9) * (0.1 + rng.next());
        let (lo, hi) = (
            centre - span * rng.next(),
            centre + span * rng.next() + 1e-300,
        );
        if hi <= lo || hi.is_nan() {
            continue;
        }
        let h = 150 + (rng.next() * 600.0) as u32;
        let degrees = i % 3 == 0;
        let axis = if degrees {
            Axis::degrees("phase")
        } else {
            Axis::linear("y")
        };
        let fig = panel_with_y(axis, lo, hi, h);
        let l = labels(&fig, true);
        assert!(
            l.len() >= 3,
            "range {lo}..{hi} (height {h}, degrees {degrees}): labels {l:?}"
        );
        let mut names: Vec<&str> = l.iter().map(|(_, s)| s.as_str()).collect();
        names.dedup();
        assert_eq!(names.len(), l.len(), "{lo}..{hi}: repeated labels {l:?}");
    }
    // Log axes: ranges from a factor 1.01 to 30 decades.
    for _ in 0..300 {
        let e0 = -20.0 + 30.0 * rng.next();
        let decades = 10f64.powf(-2.3 + 3.8 * rng.next());
        let (lo, hi) = (10f64.powf(e0), 10f64.powf(e0 + decades));
        let h = 150 + (rng.next() * 600.0) as u32;
        let fig = Figure::new("").size(700, h).panel(
            Panel::new(Axis::linear("x"), Axis::log("y").range(lo, hi)).series(Series::line(
                "",
                [0.0, 1.0],
                [lo, hi],
            )),
        );
        let l = labels(&fig, true);
        assert!(l.len() >= 3, "log range {lo:e}..{hi:e} (height {h}): {l:?}");
        let mut names: Vec<&str> = l.iter().map(|(_, s)| s.as_str()).collect();
        names.dedup();
        assert_eq!(
            names.len(),
            l.len(),
            "{lo:e}..{hi:e}: repeated labels {l:?}"
        );
    }
}

#[test]
fn a_short_doppler_panel_reads_on_three_ticks() {
    // The case of the pulling figure's Doppler panel: +-0.65 MHz on a short panel used to
    // get a 1 MHz step, i.e. the single tick "0".
    let t: Vec<f64> = (0..500).map(|i| i as f64 * 20.0).collect();
    let d: Vec<f64> = t.iter().map(|t| 0.62 * (t / 900.0).sin()).collect();
    let fig = Figure::new("")
        .size(900, 650)
        .heights(&[2.0, 1.0])
        .panel(Panel::linear("t", "a").series(Series::line("", &t, &d)))
        .panel(Panel::linear("t", "Doppler [MHz]").series(Series::line("", &t, &d)));
    let f = &fig.frames().unwrap()[1];
    let n = f.y_ticks.iter().filter(|t| t.label.is_some()).count();
    assert!(n >= 3, "{:?}", f.y_ticks);
    assert!(fig.check().unwrap().is_empty());
}

#[test]
fn phase_axes_tick_at_multiples_of_90_or_45_degrees() {
    for (lo, hi, step) in [
        (-180.0, 180.0, 90.0),
        (-200.0, 200.0, 90.0),
        (-270.0, 0.0, 90.0),
        (-60.0, 60.0, 45.0),
        (-100.0, 10.0, 45.0),
    ] {
        let l = labels(&panel_with_y(Axis::degrees("phase"), lo, hi, 300), true);
        assert!(l.len() >= 3, "{lo}..{hi}: {l:?}");
        for (v, _) in &l {
            assert!(
                (v / step - (v / step).round()).abs() < 1e-12,
                "{lo}..{hi}: {l:?}"
            );
        }
    }
    // A wide (unwrapped) range coarsens to multiples of 90 deg that leave room for labels.
    let l = labels(
        &panel_with_y(Axis::degrees("phase"), -3600.0, 0.0, 300),
        true,
    );
    assert!(l.len() >= 3 && l.len() <= 12, "{l:?}");
    for (v, _) in &l {
        assert!((v / 90.0 - (v / 90.0).round()).abs() < 1e-12);
    }
}

#[test]
fn phase_series_do_not_draw_the_wraps() {
    // arg of exp(-i 2 pi f tau) wraps every 1/tau; a line through the wrapped values would
    // cross the whole panel at every wrap.
    let f: Vec<f64> = (0..2000).map(|i| 0.01 * i as f64).collect();
    let ph: Vec<f64> = f
        .iter()
        .map(|f| {
            Complex64::from_polar(1.0, -std::f64::consts::TAU * f * 0.3)
                .arg()
                .to_degrees()
        })
        .collect();
    let fig = Figure::new("").panel(
        Panel::new(
            Axis::linear("f"),
            Axis::degrees("phase").range(-180.0, 180.0),
        )
        .series(Series::phase("", &f, &ph).color(Color::VERMILLION)),
    );
    let fr = &fig.frames().unwrap()[0];
    let svg = fig.to_svg_string().unwrap();
    let lines = polylines(&svg, Color::VERMILLION);
    // 20 Hz / (1/0.3 s) = 6 wraps: 7 pieces.
    assert_eq!(lines.len(), 7);
    let h = (fr.bottom - fr.top) as f64;
    for l in &lines {
        for w in l.windows(2) {
            assert!(((w[1].1 - w[0].1) as f64).abs() < 0.2 * h, "{w:?}");
        }
    }
}

/// The green-channel deficit (ink) inside the plot area of a PNG of `fig` drawn in red.
fn ink(fig: &Figure) -> f64 {
    let png = fig.to_png_bytes().unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(png));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    let f = &fig.frames().unwrap()[0];
    let w = info.width as usize;
    let mut sum = 0.0;
    for y in (f.top + 3) as usize..(f.bottom - 2) as usize {
        for x in (f.left + 3) as usize..(f.right - 2) as usize {
            sum += 1.0 - buf[(y * w + x) * 3 + 1] as f64 / 255.0;
        }
    }
    sum
}

#[test]
fn wide_strokes_are_equally_wide_at_every_angle() {
    // One 2 px segment per figure: horizontal, at 45 deg, at 30 deg, steep. Ink = width x
    // length (butt ends), so ink / length must be 2 px whatever the angle. Plotters' own
    // wide line gave 1.4 px at 45 deg.
    let base = |x: [f64; 2], y: [f64; 2]| {
        Figure::new("").size(600, 600).panel(
            Panel::new(
                Axis::linear("").range(0.0, 1.0),
                Axis::linear("").range(0.0, 1.0),
            )
            .grid(false)
            .legend(Legend::Hidden)
            .series(Series::line("", x, y).color(Color::rgb(255, 0, 0))),
        )
    };
    let probe = base([0.0, 1.0], [0.0, 1.0]);
    let f = &probe.frames().unwrap()[0];
    let (w, h) = ((f.right - f.left) as f64, (f.bottom - f.top) as f64);
    for deg in [0.0f64, 30.0, 45.0, 60.0, 80.0] {
        // A segment of 300 px at `deg` in pixels, centred on the plot area.
        let (dx, dy) = (
            150.0 * deg.to_radians().cos(),
            150.0 * deg.to_radians().sin(),
        );
        let fig = base([0.5 - dx / w, 0.5 + dx / w], [0.5 - dy / h, 0.5 + dy / h]);
        let width = ink(&fig) / 300.0;
        assert!((width - 2.0).abs() < 0.1, "{deg} deg: {width} px wide");
    }
}

#[test]
fn automatic_legends_avoid_the_data() {
    // A line along the top edge: both top corners are taken, the legend goes below.
    let x: Vec<f64> = (0..200).map(|i| i as f64).collect();
    let top: Vec<f64> = x.iter().map(|_| 1.0).collect();
    let low: Vec<f64> = x.iter().map(|x| -1.0 + 0.001 * x).collect();
    let fig = Figure::new("").panel(
        Panel::linear("x", "y")
            .series(Series::line("top", &x, &top))
            .series(Series::line("low", &x, &low))
            .y_range(-1.2, 1.05),
    );
    let f = &fig.frames().unwrap()[0];
    let b = f.legend.unwrap();
    assert!(
        matches!(b.position, Legend::BottomRight | Legend::BottomLeft),
        "{b:?}"
    );
    assert!(b.y0 as f64 > f.y_px(1.0).unwrap() + 1.0, "{b:?}");
    assert!(fig.check().unwrap().is_empty());

    // Data everywhere: no corner is free, the legend goes outside, right of the plot area.
    let mut rng = Rng(7);
    let xs: Vec<f64> = (0..4000).map(|i| i as f64).collect();
    let ys: Vec<f64> = xs.iter().map(|_| rng.next()).collect();
    let fig =
        Figure::new("").panel(Panel::linear("x", "y").series(Series::line("noise", &xs, &ys)));
    let f = &fig.frames().unwrap()[0];
    let b = f.legend.unwrap();
    assert_eq!(b.position, Legend::Outside);
    assert!(b.x0 > f.right && b.x1 <= f.cell.2);
    assert!(fig.check().unwrap().is_empty());

    // Stacked panels keep one right edge when one legend goes outside.
    let fig = Figure::new("")
        .panel(Panel::linear("x", "y").series(Series::line("noise", &xs, &ys)))
        .panel(Panel::linear("x", "y").series(Series::line("", &xs, &ys)));
    let fr = fig.frames().unwrap();
    assert_eq!(fr[0].right, fr[1].right);
}

#[test]
fn the_check_finds_a_legend_on_data_and_too_few_ticks() {
    // A horizontal line of width 2 through a legend placed on it explicitly: the check
    // must see it, covering the box width plus the stroke's half width at each side (the
    // line runs past both edges of the plot area).
    let x = [0.0, 10.0];
    let fig = Figure::new("").panel(
        Panel::linear("x", "y")
            .series(Series::line("flat", x, [1.0, 1.0]))
            .series(Series::line("other", x, [0.0, 0.0]))
            .x_range(2.0, 8.0)
            .y_range(0.0, 2.0)
            .legend(Legend::TopRight),
    );
    let mut g = fig.geometry().unwrap();
    let b = g[0].frame.legend.unwrap();
    let yl = g[0].frame.y_px(1.0).unwrap();
    assert!(
        check(&g).is_empty(),
        "legend at the top, line at mid height"
    );
    // Move the line into the box's rows: now it crosses the box.
    let mid = 0.5 * (b.y0 + b.y1) as f64;
    for (line, _) in g[0].drawn.lines.iter_mut() {
        if (line[0].1 - yl).abs() < 1e-9 {
            for p in line.iter_mut() {
                p.1 = mid;
            }
        }
    }
    let problems = check(&g);
    match problems.as_slice() {
        [Problem::LegendCoversData {
            panel: 0,
            covered_px,
        }] => {
            let expect = (b.x1 - b.x0) as f64 + 2.0;
            assert!(
                (covered_px - expect).abs() < 1e-6,
                "{covered_px} vs {expect}"
            );
        }
        other => panic!("{other:?}"),
    }
    // Two labelled ticks left on x: reported.
    let mut g = fig.geometry().unwrap();
    let mut n = 0;
    for t in g[0].frame.x_ticks.iter_mut() {
        if t.label.is_some() {
            n += 1;
            if n > 2 {
                t.label = None;
            }
        }
    }
    assert_eq!(
        check(&g),
        vec![Problem::TooFewTicks {
            panel: 0,
            axis: 'x',
            labels: 2
        }]
    );
}

#[test]
fn bode_marks_the_unity_gain_frequencies() {
    // L = wc/s: one crossing at wc / 2 pi = 1 Hz with arg L = -90 deg.
    let wc = std::f64::consts::TAU;
    let g = Lti::Zpk {
        k: wc,
        zeros: vec![],
        poles: vec![Complex64::new(0.0, 0.0)],
    };
    let lp = Loop::new(g, Arm::Unity);
    let grid: Vec<f64> = (0..=400)
        .map(|i| 10f64.powf(-2.0 + i as f64 / 100.0))
        .collect();
    let fig = bode_figure(&lp, &grid, None, "integrator");
    let markers = |k: usize| -> Vec<(f64, f64)> {
        fig.panels[k]
            .0
            .items
            .iter()
            .filter_map(|it| match it {
                Item::Marker { x, y, .. } => Some((*x, *y)),
                _ => None,
            })
            .collect()
    };
    let m = markers(0);
    assert_eq!(m.len(), 1);
    assert!((m[0].0 - 1.0).abs() < 1e-9 && m[0].1 == 0.0, "{m:?}");
    let p = markers(1);
    assert!((p[0].1 + 90.0).abs() < 1e-6, "{p:?}");
    assert!(fig.panels[1].0.y.degrees);
    assert!(fig.check().unwrap().is_empty(), "{:?}", fig.check());
}

#[test]
fn analyze_figures_pass_the_check() {
    let design = Design::preset("grace-fo").unwrap();
    let settings = MarginSettings::default();
    let a = analyze_design(&design, &settings);
    let lp = delayed_loop(&design);
    let grid = frequency_grid(&settings.grid, &lp.nulls(settings.grid.f_max));
    let le = econ_loop(&design).unwrap();
    let eg = frequency_grid(&settings.grid, &[]);
    let bode = bode_figure(&lp, &grid, Some((&le, &eg)), "bode");
    // Both UGFs of the design are marked, where |L| = 1.
    let ugf: Vec<f64> = bode.panels[0]
        .0
        .items
        .iter()
        .filter_map(|it| match it {
            Item::Marker { x, .. } => Some(*x),
            _ => None,
        })
        .collect();
    assert_eq!(ugf.len(), 2);
    let c = &a.delayed.margins;
    assert!((ugf[0] / c.lower_ugf.unwrap().f - 1.0).abs() < 1e-9);
    assert!((ugf[1] / c.upper_ugf.unwrap().f - 1.0).abs() < 1e-9);
    for fig in [
        bode,
        nyquist_figure(&lp, &grid, "nyquist"),
        budget_figure(&a.budget, "budget"),
    ] {
        let p = fig.check().unwrap();
        assert!(p.is_empty(), "{}: {p:?}", fig.title);
        let svg = fig.to_svg_string().unwrap();
        assert!(!svg.contains("sqrt(Hz)"), "{}", fig.title);
    }
}

#[test]
fn library_example_figures_pass_the_check() {
    // The shapes of the gallery: log-log with a band and a reference line, a stacked time
    // series, a Nyquist zoom with a circle and markers.
    let f: Vec<f64> = (0..2000)
        .map(|i| 10f64.powf(-4.0 + 6.0 * i as f64 / 1999.0))
        .collect();
    let asd: Vec<f64> = f
        .iter()
        .map(|f| 30.0 * (1.0 + (1e-2 / f).powi(2)).sqrt())
        .collect();
    let lo: Vec<f64> = asd.iter().map(|a| a * 0.7).collect();
    let hi: Vec<f64> = asd.iter().map(|a| a * 1.4).collect();
    let t: Vec<f64> = (0..20000).map(|i| i as f64 * 1e-2).collect();
    let y: Vec<f64> = t.iter().map(|t| (t * 0.05).sin() * 1e3).collect();
    let th: Vec<f64> = (0..400).map(|i| i as f64 * 0.05).collect();
    let re: Vec<f64> = th.iter().map(|t| -1.5 + 0.1 * t).collect();
    let im: Vec<f64> = th.iter().map(|t| 0.5 * t.sin()).collect();
    let figs = [
        Figure::new("asd").panel(
            Panel::loglog("Frequency [Hz]", "ASD [Hz/√Hz]")
                .series(Series::line("noise", &f, &asd).with_band(&lo, &hi))
                .hline(100.0, Style::new().dashed(), "requirement"),
        ),
        Figure::new("series")
            .share_x()
            .heights(&[3.0, 1.0])
            .panel(Panel::linear("", "f [Hz]").series(Series::line("one-way", &t, &y)))
            .panel(Panel::linear("Time [s]", "r").series(Series::step(
                "resid",
                &t[..200],
                &y[..200],
            ))),
        Figure::new("nyquist").panel(
            Panel::new(Axis::linear("Re L"), Axis::linear("Im L"))
                .equal_aspect()
                .series(Series::line("L", &re, &im))
                .circle(-1.0, 0.0, 1.0, Style::new(), "|1+L| = 1")
                .marker(-1.0, 0.0, Marker::Cross, Style::new(), "-1"),
        ),
    ];
    for fig in &figs {
        let p = fig.check().unwrap();
        assert!(p.is_empty(), "{}: {p:?}", fig.title);
        assert_eq!(
            fig.frames().unwrap()[0].x_scale == Scale::Log10,
            fig.title == "asd"
        );
    }
}
