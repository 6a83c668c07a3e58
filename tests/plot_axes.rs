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
