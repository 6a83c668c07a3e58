//! Shared helper of the plot tests: reading back the polylines of an SVG.

use armlock::plot::Color;

/// Polylines (as lists of points) stroked in colour `c` in an SVG written by plotters.
pub fn polylines(svg: &str, c: Color) -> Vec<Vec<(i32, i32)>> {
    let stroke = format!("stroke=\"#{:02X}{:02X}{:02X}\"", c.r, c.g, c.b);
    svg.split("<polyline")
        .skip(1)
        .filter(|s| s.split("/>").next().unwrap().contains(&stroke))
        .map(|s| {
            let pts = s
                .split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            pts.split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}
