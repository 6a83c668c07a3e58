//! Min/max decimation keeps every bucket's extremes; long series give small SVGs.

use crate::common::plot::polylines;
use armlock::plot::{decimate_minmax, Color, Figure, Panel, Series};
use proptest::prelude::*;

fn bucket(x: f64, r: (f64, f64), n: usize) -> i64 {
    (((x - r.0) / (r.1 - r.0) * n as f64).floor()).clamp(-1.0, n as f64) as i64
}

proptest! {
    #[test]
    fn keeps_min_and_max_of_every_bucket(
        mut xs in prop::collection::vec(0.0..100.0f64, 1..400),
        ys_seed in prop::collection::vec(-1e3..1e3f64, 400),
        buckets in 1usize..60,
    ) {
        xs.sort_by(f64::total_cmp);
        let ys = &ys_seed[..xs.len()];
        let r = (0.0, 100.0);
        let keep = decimate_minmax(&xs, ys, r, buckets);
        prop_assert!(keep.windows(2).all(|w| w[0] < w[1]), "ascending, unique");
        prop_assert!(keep.len() <= 4 * (buckets + 2));
        for b in -1..=buckets as i64 {
            let idx: Vec<usize> = (0..xs.len()).filter(|&i| bucket(xs[i], r, buckets) == b).collect();
            if idx.is_empty() { continue; }
            let lo = idx.iter().map(|&i| ys[i]).fold(f64::INFINITY, f64::min);
            let hi = idx.iter().map(|&i| ys[i]).fold(f64::NEG_INFINITY, f64::max);
            let kept: Vec<f64> = keep.iter().filter(|&&i| bucket(xs[i], r, buckets) == b).map(|&i| ys[i]).collect();
            prop_assert!(kept.contains(&lo) && kept.contains(&hi), "bucket {b}: min {lo} max {hi} kept {kept:?}");
            // First and last of the bucket are kept so the joins to neighbours are exact.
            prop_assert!(keep.contains(&idx[0]) && keep.contains(idx.last().unwrap()));
        }
    }

    #[test]
    fn unsorted_and_non_finite_input_is_safe(
        xs in prop::collection::vec(prop_oneof![-10.0..110.0f64, Just(f64::NAN)], 0..200),
        ys in prop::collection::vec(prop_oneof![-1.0..1.0f64, Just(f64::INFINITY)], 0..200),
    ) {
        let n = xs.len().min(ys.len());
        let keep = decimate_minmax(&xs, &ys, (0.0, 100.0), 7);
        for i in 0..n {
            if !(xs[i].is_finite() && ys[i].is_finite()) {
                prop_assert!(keep.contains(&i), "break point {i} kept");
            }
        }
        prop_assert!(keep.iter().all(|&i| i < n));
    }
}

#[test]
fn million_point_series_gives_small_svg_with_exact_envelope() {
    let n = 1_000_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    // A slow sine plus a deterministic pseudo-random jitter, and a single spike.
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut y: Vec<f64> = t
        .iter()
        .map(|t| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (t * 0.01).sin() + 0.1 * ((state >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect();
    y[654_321] = 5.0;
    let c = Color::rgb(1, 2, 3);
    let fig = Figure::new("long")
        .panel(Panel::linear("t [s]", "y").series(Series::line("y", &t, &y).color(c)));
    let svg = fig.to_svg_string().unwrap();
    assert!(
        svg.len() < 200_000,
        "SVG of 10^6 points is {} bytes",
        svg.len()
    );
    // The spike and the global minimum are drawn at their exact pixel rows.
    let f = &fig.frames().unwrap()[0];
    let ys_px: Vec<i32> = polylines(&svg, c)
        .into_iter()
        .flatten()
        .map(|(_, y)| y)
        .collect();
    let ymin = y.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(
        *ys_px.iter().min().unwrap(),
        f.y_px(5.0).unwrap().round() as i32
    );
    assert_eq!(
        *ys_px.iter().max().unwrap(),
        f.y_px(ymin).unwrap().round() as i32
    );
}
