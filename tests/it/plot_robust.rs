//! Hostile values never panic: rendering either succeeds or returns an `Error`.

use armlock::plot::{Axis, Figure, Marker, Panel, Series, Style};
use proptest::prelude::*;

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e-300),
        Just(1e300),
        Just(-1e300),
        Just(f64::MIN_POSITIVE),
        Just(1.0 + 1e-15),
        -10.0..10.0f64,
        1e-6..1e6f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    #[test]
    fn never_panics(
        xs in prop::collection::vec(wild(), 1..30),
        ys in prop::collection::vec(wild(), 1..30),
        logx: bool,
        logy: bool,
        equal: bool,
        r in prop_oneof![wild(), 0.1..5.0f64],
        c in wild(),
        range in prop::option::of((wild(), wild())),
    ) {
        let n = xs.len().min(ys.len());
        let ax = |log: bool, l: &str| if log { Axis::log(l) } else { Axis::linear(l) };
        let mut x = ax(logx, "x");
        if let Some((a, b)) = range {
            x = x.range(a, b);
        }
        let mut p = Panel::new(x, ax(logy, "y"))
            .series(Series::line("line", &xs[..n], &ys[..n]).dashed())
            .series(Series::points("pts", &xs[..n], &ys[..n]))
            .series(Series::step("step", &xs[..n], &ys[..n]))
            .series(Series::band("band", &xs[..n], &ys[..n], &xs[..n]))
            .hline(c, Style::new(), "h")
            .vline(r, Style::new().dash_dot(), "v")
            .marker(c, r, Marker::Square, Style::new(), "m")
            .text(c, c, "note");
        if r.is_finite() && r > 0.0 {
            p = p
                .circle(c, c, r, Style::new(), "circle")
                .circle(c, 0.0, r, Style::new().dotted(), "");
        }
        if equal {
            p = p.equal_aspect();
        }
        let fig = Figure::new("wild").size(400, 300).panel(p);
        let svg = fig.to_svg_string();
        let png = fig.to_png_bytes();
        // Both backends agree on whether the figure can be drawn.
        prop_assert_eq!(svg.is_ok(), png.is_ok());
        prop_assert_eq!(svg.is_ok(), fig.frames().is_ok());
    }
}
