//! Issue 14 item 20: every text a figure emits is escaped in the SVG (the five XML specials
//! as entities, control characters dropped), whatever the caller validated.

use armlock::plot::{Figure, Panel, Series, Style};

/// The hostile name: every XML special, a quote of each kind, NUL, ESC, a newline.
const NAME: &str = "a<&\"'>b\u{1b}[31m\u{0}c\nd";

/// Checks that `svg` is well-formed as far as text goes: no control characters but newline
/// and tab (XML 1.0 allows no others), every `&` opens a known entity, and inside element
/// content no `<` or `>` outside tags (a raw `<` from a label would open a bogus tag).
fn assert_xml_text_ok(svg: &str) {
    for (i, c) in svg.char_indices() {
        assert!(
            !c.is_control() || c == '\n' || c == '\t' || c == '\r',
            "control U+{:04X} at byte {i}",
            c as u32
        );
    }
    for (i, _) in svg.match_indices('&') {
        let rest = &svg[i..];
        assert!(
            ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;", "&#"]
                .iter()
                .any(|e| rest.starts_with(e)),
            "bare & at byte {i}: {}",
            &rest[..rest.len().min(20)]
        );
    }
    // Tags: every `<` starts a tag name or `/`, `?`, `!`, and every tag closes before the
    // next `<`, so no text `<` or a quote ending an attribute early survives.
    let mut rest = svg;
    while let Some(i) = rest.find('<') {
        let after = &rest[i + 1..];
        let c = after.chars().next().unwrap_or(' ');
        assert!(
            c.is_ascii_alphabetic() || "/?!".contains(c),
            "`<` not opening a tag: {}",
            &after[..after.len().min(30)]
        );
        let end = after.find('>').expect("tag never closes");
        let tag = &after[..end];
        assert!(!tag.contains('<'), "`<` inside a tag: {tag}");
        // Attribute values are quoted: an even number of `"`.
        assert_eq!(tag.matches('"').count() % 2, 0, "unbalanced quotes: {tag}");
        rest = &after[end + 1..];
    }
}

#[test]
fn hostile_names_are_escaped_in_every_text_of_the_svg() {
    let f: Vec<f64> = (1..=100).map(|i| i as f64).collect();
    let y: Vec<f64> = f.iter().map(|f| 1.0 / f).collect();
    let fig = Figure::new(format!("title {NAME}")).panel(
        Panel::loglog(format!("x {NAME}"), format!("y {NAME}"))
            .title(format!("panel {NAME}"))
            .series(Series::line(format!("series {NAME}"), &f, &y))
            .hline(0.05, Style::new().dashed(), format!("line {NAME}")),
    );
    let svg = fig.to_svg_string().unwrap();
    assert_xml_text_ok(&svg);
    // The name arrives, escaped and without its control characters, in every role.
    let want = "a&lt;&amp;&quot;&apos;&gt;b[31mcd";
    for role in ["title", "x", "y", "panel", "series", "line"] {
        assert!(
            svg.contains(&format!("{role} {want}")),
            "{role}: escaped name missing from the SVG"
        );
    }
    // The PNG renders the same texts without failing.
    fig.to_png_bytes().unwrap();
}

#[test]
fn the_checker_rejects_raw_text() {
    let bad = [
        "<svg><text>a<b</text></svg>",
        "<svg><text>a & b</text></svg>",
        "<svg>\u{1b}</svg>",
    ];
    for b in bad {
        assert!(
            std::panic::catch_unwind(|| assert_xml_text_ok(b)).is_err(),
            "accepted {b:?}"
        );
    }
    assert_xml_text_ok("<svg><text a=\"1\">x &amp; y</text></svg>");
}
