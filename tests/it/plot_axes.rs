//! Axis ranges: log axes with bad values, equal aspect, error cases.

use armlock::plot::{Axis, Figure, Panel, Scale, Series, Style};
use armlock::Error;

#[test]
fn log_axes_ignore_nonpositive_and_nan() {
    // Positive finite data spans 1e-3 .. 1e2 (x) and 2e-5 .. 7e3 (y).
    let xs = [0.0, -1.0, f64::NAN, 1e-3, 0.5, 1e2, f64::INFINITY];
    let ys = [5.0, 2e-5, -3.0, 1.0, 7e3, 0.0, f64::NAN];
    let fig = Figure::new("log").panel(Panel::loglog("f", "S").series(Series::line("s", xs, ys)));
    let f = &fig.frames().unwrap()[0];
    assert_eq!(f.x_range, (1e-3, 1e2));
    assert_eq!(f.y_range, (1e-5, 1e4));
    let labels: Vec<&str> = f
        .x_ticks
        .iter()
        .filter_map(|t| t.label.as_deref())
        .collect();
    assert_eq!(labels, ["10⁻³", "10⁻²", "10⁻¹", "10⁰", "10¹", "10²"]);
    // Minor ticks at 2..9 x 10^k in each of the 5 decades.
    assert_eq!(f.x_ticks.iter().filter(|t| !t.major).count(), 5 * 8);
    // Decades map to equally spaced pixels across the whole plot area.
    assert!((f.x_px(1e-3).unwrap() - f.left as f64).abs() < 1e-9);
    assert!((f.x_px(1e2).unwrap() - f.right as f64).abs() < 1e-9);
    let d1 = f.x_px(1e-2).unwrap() - f.x_px(1e-3).unwrap();
    let d2 = f.x_px(1e2).unwrap() - f.x_px(1e1).unwrap();
    assert!((d1 - d2).abs() < 1e-9);
    assert!(fig.to_svg_string().is_ok());
    assert!(fig.to_png_bytes().is_ok());
}

#[test]
fn linear_auto_range_pads_four_percent() {
    let fig = Figure::new("lin").panel(Panel::linear("t", "y").series(Series::line(
        "",
        [0.0, 10.0],
        [-1.0, 3.0],
    )));
    let f = &fig.frames().unwrap()[0];
    assert!((f.x_range.0 + 0.4).abs() < 1e-12 && (f.x_range.1 - 10.4).abs() < 1e-12);
    assert!((f.y_range.0 + 1.16).abs() < 1e-12 && (f.y_range.1 - 3.16).abs() < 1e-12);
}

#[test]
fn equal_aspect_nyquist_circle_is_a_circle() {
    let th: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
    let re: Vec<f64> = th.iter().map(|t| -3.0 + 4.0 * (t / 10.0)).collect();
    let im: Vec<f64> = th.iter().map(|t| 0.5 * t.sin()).collect();
    let fig = Figure::new("Nyquist").size(900, 600).panel(
        Panel::new(Axis::linear("Re L"), Axis::linear("Im L"))
            .equal_aspect()
            .series(Series::line("L", &re, &im))
            .circle(-1.0, 0.0, 1.0, Style::new(), "unit circle around -1"),
    );
    let f = &fig.frames().unwrap()[0];
    let (ux, uy) = f.units_per_pixel();
    assert!((ux / uy - 1.0).abs() < 1e-12, "{ux} vs {uy}");
    // The data (x from -3 to 1) still fits.
    assert!(f.x_range.0 <= -3.0 && f.x_range.1 >= 1.0);
    let svg = fig.to_svg_string().unwrap();
    let circle = svg
        .split("<circle")
        .nth(1)
        .expect("an svg <circle> element")
        .split("/>")
        .next()
        .unwrap()
        .to_string();
    let attr = |name: &str| -> f64 {
        let key = format!(" {name}=\"");
        circle
            .split(&key)
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (px, py) = f.to_pixel(-1.0, 0.0).unwrap();
    assert_eq!(attr("cx"), px.round());
    assert_eq!(attr("cy"), py.round());
    assert_eq!(attr("r"), (1.0 / ux).round());
}

#[test]
fn equal_aspect_keeps_an_explicit_zoom() {
    let fig = Figure::new("zoom").panel(
        Panel::new(Axis::linear("Re").range(-1.5, -0.5), Axis::linear("Im"))
            .equal_aspect()
            .series(Series::line("L", [-3.0, 0.0], [-40.0, 2.0])),
    );
    let f = &fig.frames().unwrap()[0];
    assert_eq!(f.x_range, (-1.5, -0.5));
    let (ux, uy) = f.units_per_pixel();
    assert!((ux / uy - 1.0).abs() < 1e-12);
    // The automatic axis is centred on 0 (it contains 0).
    assert!((f.y_range.0 + f.y_range.1).abs() < 1e-12);
}

fn is_input(r: armlock::Result<impl std::fmt::Debug>, needle: &str) {
    match r {
        Err(e @ Error::Input { .. }) => {
            assert!(e.to_string().contains(needle), "{e} lacks {needle:?}");
            assert_eq!(e.exit_code(), 2);
        }
        other => panic!("expected an input error, got {other:?}"),
    }
}

#[test]
fn errors_not_panics() {
    is_input(Figure::new("empty").to_svg_string(), "no panels");
    is_input(Figure::new("empty").to_png_bytes(), "no panels");
    let empty: [f64; 0] = [];
    is_input(
        Figure::new("e")
            .panel(Panel::linear("x", "y").series(Series::line("nothing", empty, empty)))
            .to_svg_string(),
        "series 'nothing'",
    );
    is_input(
        Figure::new("e")
            .panel(Panel::linear("x", "y").series(Series::line("odd", [1.0, 2.0], [1.0])))
            .to_svg_string(),
        "2 x values but 1 y values",
    );
    is_input(
        Figure::new("e")
            .panel(Panel::loglog("x", "y").series(Series::line("zeros", [0.0, -1.0], [1.0, 2.0])))
            .to_svg_string(),
        "x axis",
    );
    is_input(
        Figure::new("e")
            .panel(Panel::linear("x", "y"))
            .to_png_bytes(),
        "no drawable data",
    );
    is_input(
        Figure::new("e")
            .panel(
                Panel::loglog("x", "y")
                    .x_range(-1.0, 10.0)
                    .series(Series::line("s", [1.0], [1.0])),
            )
            .to_svg_string(),
        "x range",
    );
    is_input(
        Figure::new("e")
            .grid(1, 1)
            .panel(Panel::linear("x", "y").series(Series::line("s", [1.0], [1.0])))
            .panel(Panel::linear("x", "y").series(Series::line("s", [1.0], [1.0])))
            .to_svg_string(),
        "no free cell",
    );

    let ok = Figure::new("ok").panel(Panel::linear("x", "y").series(Series::line(
        "s",
        [1.0, 2.0],
        [1.0, 2.0],
    )));
    let bad = std::path::Path::new("/nonexistent-dir-armlock/sub/fig.svg");
    match ok.write_svg(bad) {
        Err(Error::Io { path, .. }) => assert_eq!(path, bad),
        other => panic!("expected Io error, got {other:?}"),
    }
    match ok.write_png(bad.with_extension("png")) {
        Err(Error::Io { path, .. }) => assert_eq!(path, bad.with_extension("png")),
        other => panic!("expected Io error, got {other:?}"),
    }
    // A single point and a constant series still get a usable range.
    let f = &Figure::new("one")
        .panel(
            Panel::new(Axis::log("x"), Axis::linear("y")).series(Series::line("s", [5.0], [0.0])),
        )
        .frames()
        .unwrap()[0];
    assert_eq!(f.x_range, (1.0, 10.0));
    assert_eq!(f.y_range, (-1.0, 1.0));
    assert_eq!(f.x_scale, Scale::Log10);
}

#[test]
fn stacked_panels_share_the_plot_edges() {
    let f: Vec<f64> = (0..500)
        .map(|i| 10f64.powf(-4.0 + 6.0 * i as f64 / 499.0))
        .collect();
    let ph: Vec<f64> = f.iter().map(|f| -90.0 - 10.0 * f.log10()).collect();
    let fig = Figure::new("Bode")
        .heights(&[2.0, 1.0])
        .panel(Panel::loglog("", "|L|").series(Series::line("|L|", &f, &f)))
        .panel(
            Panel::semilogx("Frequency [Hz]", "Phase [deg]").series(Series::line("arg L", &f, &ph)),
        );
    let fr = fig.frames().unwrap();
    assert_eq!(fr[0].left, fr[1].left);
    assert_eq!(fr[0].right, fr[1].right);
    // Row heights follow the 2:1 weights (cells, within rounding).
    let h0 = fr[0].cell.3 - fr[0].cell.1;
    let h1 = fr[1].cell.3 - fr[1].cell.1;
    assert!((h0 - 2 * h1).abs() <= 2, "{h0} vs {h1}");
    // Too many panels for the height is an error, not a garbled figure.
    let mut crowded = Figure::new("crowded").size(400, 300);
    for _ in 0..12 {
        crowded =
            crowded.panel(Panel::linear("x", "y").series(Series::line("", [0.0, 1.0], [0.0, 1.0])));
    }
    assert!(matches!(
        crowded.to_svg_string(),
        Err(armlock::Error::Input { .. })
    ));
}

#[test]
fn explicit_tick_step_and_outside_legend() {
    let x = [1e-3, 1e1];
    let y = [-170.0, 170.0];
    let panel = Panel::new(
        Axis::log("f [Hz]"),
        Axis::linear("phase [deg]").range(-180.0, 180.0).step(90.0),
    )
    .series(Series::line("a long legend label for the phase", x, y));
    let inside = Figure::new("p").panel(panel.clone());
    let outside = Figure::new("p").panel(panel.legend(armlock::plot::Legend::Outside));
    let fi = &inside.frames().unwrap()[0];
    let fo = &outside.frames().unwrap()[0];
    let vals: Vec<f64> = fi.y_ticks.iter().map(|t| t.value).collect();
    assert_eq!(vals, [-180.0, -90.0, 0.0, 90.0, 180.0]);
    let labels: Vec<&str> = fi
        .y_ticks
        .iter()
        .filter_map(|t| t.label.as_deref())
        .collect();
    assert_eq!(labels, ["\u{2212}180", "\u{2212}90", "0", "90", "180"]);
    // The outside legend takes room from the plot area, to the right.
    assert!(fo.right < fi.right - 100, "{} vs {}", fo.right, fi.right);
    assert_eq!(fo.left, fi.left);
    let svg = outside.to_svg_string().unwrap();
    let label_x: i32 = svg
        .split("<text")
        .find(|t| t.contains("a long legend label"))
        .and_then(|t| t.split("x=\"").nth(1))
        .and_then(|t| t.split('"').next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    assert!(
        label_x > fo.right,
        "legend text at x = {label_x}, plot ends at {}",
        fo.right
    );
}

#[test]
fn long_x_tick_labels_do_not_collide() {
    // GPS-like times: labels need ~9 significant digits.
    let t0 = 1.3e9;
    let fig = Figure::new("t").size(330, 250).panel(
        Panel::linear("GPS time [s]", "y").series(Series::line("", [t0, t0 + 100.0], [0.0, 1.0])),
    );
    let f = &fig.frames().unwrap()[0];
    let mut xs: Vec<(f64, usize)> = f
        .x_ticks
        .iter()
        .filter_map(|t| Some((f.x_px(t.value)?, t.label.as_ref()?.chars().count())))
        .collect();
    xs.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(xs.len() >= 2);
    // Generous bound on the label width: 11 px per character at 17 px font.
    for w in xs.windows(2) {
        let need = 0.5 * 11.0 * (w[0].1 + w[1].1) as f64;
        assert!(w[1].0 - w[0].0 >= need, "labels {w:?} overlap");
    }
    // Labels distinguish the ticks.
    let labels: std::collections::HashSet<_> =
        f.x_ticks.iter().filter_map(|t| t.label.clone()).collect();
    assert_eq!(labels.len(), f.x_ticks.len());
}

#[test]
fn share_x_gives_stacked_panels_one_time_axis() {
    let t: Vec<f64> = (0..=100).map(|i| i as f64).collect();
    let fig = Figure::new("ts")
        .share_x()
        .panel(Panel::linear("", "y").series(Series::line("y", &t, &t)))
        .panel(Panel::linear("t [s]", "r").series(Series::line("r", &t[..11], &t[..11])))
        .panel(
            Panel::linear("t [s]", "z")
                .x_range(3.0, 4.0)
                .series(Series::line("z", &t, &t)),
        );
    let f = fig.frames().unwrap();
    // 0..100 padded by 4 % on both panels with an automatic x axis; the explicit one is kept.
    assert!((f[0].x_range.0 + 4.0).abs() < 1e-12 && (f[0].x_range.1 - 104.0).abs() < 1e-12);
    assert_eq!(f[0].x_range, f[1].x_range);
    assert_eq!(f[2].x_range, (3.0, 4.0));
    // y ranges stay per panel.
    assert!(f[1].y_range.1 < 11.0);
}

#[test]
fn a_short_panel_still_gets_two_labelled_y_ticks() {
    let fig = Figure::new("ts")
        .heights(&[3.0, 1.0])
        .panel(Panel::linear("", "y").series(Series::line("", [0.0, 1.0], [0.0, 1.0])))
        .panel(Panel::linear("t", "r").series(Series::line("", [0.0, 1.0], [0.0, 0.3])));
    let f = &fig.frames().unwrap()[1];
    assert!(
        f.bottom - f.top < 70,
        "a short panel: {} px",
        f.bottom - f.top
    );
    let inside = f
        .y_ticks
        .iter()
        .filter(|t| t.label.is_some() && t.value >= f.y_range.0 && t.value <= f.y_range.1)
        .count();
    assert!(inside >= 2, "{:?}", f.y_ticks);
}
