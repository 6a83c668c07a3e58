//! Rendering with the embedded font: PNG size and content, SVG text, line breaks at NaN.

use crate::common::plot::polylines;
use armlock::plot::{Color, Figure, Panel, Series, Style, PALETTE};

fn asd_figure() -> Figure {
    let f: Vec<f64> = (1..=500).map(|i| i as f64 * 0.02).collect();
    let a: Vec<f64> = f.iter().map(|f| 1e-2 / f).collect();
    let b: Vec<f64> = f.iter().map(|f| 3e-3 / f.sqrt()).collect();
    Figure::new("Frequency noise test").size(640, 480).panel(
        Panel::loglog("Frequency [Hz]", "ASD [Hz/√Hz]")
            .series(Series::line("free-running", &f, &a))
            .series(Series::line("arm-locked", &f, &b).dashed())
            .hline(1e-3, Style::new().color(Color::RED), "requirement"),
    )
}

/// PNG width and height from the IHDR chunk (bytes 16..24, big endian).
fn png_header_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn png_and_svg_files_render_with_embedded_font() {
    let dir = tempfile::tempdir().unwrap();
    let files = asd_figure().save(dir.path().join("sub"), "asd").unwrap();
    assert_eq!(files.len(), 2);
    let svg = std::fs::read_to_string(&files[0]).unwrap();
    let png_bytes = std::fs::read(&files[1]).unwrap();

    assert_eq!(png_header_size(&png_bytes), (640, 480));
    let dec = png::Decoder::new(std::io::Cursor::new(&png_bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (640, 480));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px: Vec<[u8; 3]> = buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let white = px.iter().filter(|p| **p == [255, 255, 255]).count();
    assert!(white > px.len() / 2, "mostly white background");
    // The first series is drawn in the first palette colour, the text in black.
    let c0 = PALETTE[0];
    let blue = px.iter().filter(|p| **p == [c0.r, c0.g, c0.b]).count();
    assert!(blue > 200, "first series visible: {blue} pixels");
    let dark = px.iter().filter(|p| p.iter().all(|&v| v < 60)).count();
    assert!(dark > 200, "text and frame visible: {dark} pixels");

    for text in [
        "Frequency noise test",
        "Frequency [Hz]",
        "ASD [Hz/√Hz]",
        "free-running",
        "arm-locked",
        "requirement",
    ] {
        assert!(svg.contains(text), "SVG lacks text {text:?}");
    }
    assert!(svg.contains("font-family=\"DejaVu Sans, sans-serif\""));
    // The SVG string and the file are the same document.
    assert_eq!(asd_figure().to_svg_string().unwrap(), svg);
}

#[test]
fn non_finite_values_break_the_line() {
    let xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let ys = [0.0, 1.0, f64::NAN, 3.0, f64::INFINITY, 5.0, 6.0];
    let c = Color::rgb(1, 2, 3);
    let fig = Figure::new("breaks")
        .panel(Panel::linear("x", "y").series(Series::line("", xs, ys).color(c)));
    let svg = fig.to_svg_string().unwrap();
    let lines = polylines(&svg, c);
    // [0,1] | [3] (a single point, nothing to draw) | [5,6]
    assert_eq!(lines.len(), 2, "{lines:?}");
    let f = &fig.frames().unwrap()[0];
    let p = |x: f64, y: f64| {
        let (a, b) = f.to_pixel(x, y).unwrap();
        (a.round() as i32, b.round() as i32)
    };
    assert_eq!(lines[0], vec![p(0.0, 0.0), p(1.0, 1.0)]);
    assert_eq!(lines[1], vec![p(5.0, 5.0), p(6.0, 6.0)]);
}

#[test]
fn grid_and_band_render() {
    let x: Vec<f64> = (1..100).map(|i| i as f64).collect();
    let y: Vec<f64> = x.iter().map(|x| x * x).collect();
    let lo: Vec<f64> = y.iter().map(|y| 0.5 * y).collect();
    let hi: Vec<f64> = y.iter().map(|y| 2.0 * y).collect();
    let fig = Figure::new("grid")
        .grid(2, 2)
        .panel_at(
            Panel::loglog("f [Hz]", "S").series(Series::line("s", &x, &y).with_band(&lo, &hi)),
            0,
            0,
            1,
            2,
        )
        .panel(Panel::linear("a", "b").series(Series::points("p", &x, &y)))
        .panel(Panel::linear("c", "d").series(Series::step("st", &x, &y)));
    let frames = fig.frames().unwrap();
    // The spanning panel covers both columns; the two others share the second row.
    assert!(frames[0].right > frames[2].left);
    assert!(frames[1].top > frames[0].bottom && frames[1].top == frames[2].top);
    let svg = fig.to_svg_string().unwrap();
    let c0 = PALETTE[0];
    let fill = format!("fill=\"#{:02X}{:02X}{:02X}\"", c0.r, c0.g, c0.b);
    assert!(
        svg.split("<polygon")
            .skip(1)
            .any(|s| s.contains(&fill) && s.contains("opacity=\"0.22\"")),
        "semi-transparent band polygon"
    );
    assert!(fig.to_png_bytes().unwrap().len() > 1000);
}
