//! The embedded font, font sizes and text measurement.

use std::sync::OnceLock;

use plotters::style::{FontDesc, FontFamily, FontStyle};

use crate::{Error, Result};

/// Font sizes in px (SVG font-size is these / 1.24, plotters' convention).
pub(crate) const TITLE_PX: f64 = 25.0;
pub(crate) const PANEL_TITLE_PX: f64 = 20.0;
pub(crate) const LABEL_PX: f64 = 19.0;
pub(crate) const TICK_PX: f64 = 17.0;
pub(crate) const LEGEND_PX: f64 = 17.0;
pub(crate) const TEXT_PX: f64 = 17.0;
/// Length of the tick marks outside the plot area.
pub(crate) const TICK_LEN: i32 = 5;

/// The font family name: the embedded DejaVu Sans is registered under this name, and SVG
/// text carries it as its `font-family`, so a browser uses DejaVu Sans when installed (same
/// metrics as the layout) and any sans-serif font otherwise.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";

/// Register the embedded DejaVu Sans (once per process), so that nothing depends on
/// system fonts.
pub(crate) fn ensure_font() -> Result<()> {
    static FONT: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        use plotters::style::register_font;
        register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "embedded DejaVu Sans regular font is invalid".to_string())?;
        register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold())
            .map_err(|_| "embedded DejaVu Sans bold font is invalid".to_string())?;
        Ok(())
    })
    .clone()
    .map_err(Error::failed)
}

/// `s` as drawn: without the characters XML 1.0 does not allow (control characters, tab
/// and newline included, since a label is one line; U+FFFE, U+FFFF). Every text of a figure
/// passes through here, so a NUL or an ESC in a design name cannot make the SVG malformed
/// whatever the caller checked. The five XML specials (`&<>"'`) are escaped as entities by
/// the SVG backend (plotters-svg `escape_and_push`), for text and attributes alike;
/// `tests/it/plot_escape.rs` checks both on a rendered figure.
pub(crate) fn clean(s: &str) -> std::borrow::Cow<'_, str> {
    let bad = |c: char| c.is_control() || c == '\u{fffe}' || c == '\u{ffff}';
    if s.chars().any(bad) {
        std::borrow::Cow::Owned(s.chars().filter(|&c| !bad(c)).collect())
    } else {
        std::borrow::Cow::Borrowed(s)
    }
}

/// Width and height of `text` in px at `size` (a rough estimate if the font fails).
///
/// Memoised: the layout measures the same tick labels many times while it chooses ticks,
/// and each plotters measurement makes its font anew (font setup and glyph layout were most
/// of a figure's layout time). Entries are bounded; the value is a pure function of the key.
pub(crate) fn text_size(text: &str, size: f64, bold: bool) -> (i32, i32) {
    use std::collections::HashMap;
    use std::sync::Mutex;
    type Key = (String, u64, bool);
    static CACHE: OnceLock<Mutex<HashMap<Key, (i32, i32)>>> = OnceLock::new();
    const MAX_ENTRIES: usize = 1 << 14;
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    let key = (text.to_string(), size.to_bits(), bold);
    if let Some(v) = cache.lock().ok().and_then(|c| c.get(&key).copied()) {
        return v;
    }
    let v = measure(text, size, bold);
    if let Ok(mut c) = cache.lock() {
        if c.len() >= MAX_ENTRIES {
            c.clear();
        }
        c.insert(key, v);
    }
    v
}

fn measure(text: &str, size: f64, bold: bool) -> (i32, i32) {
    let text = &*clean(text);
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    match FontDesc::new(FontFamily::Name(FAMILY), size, style).box_size(text) {
        Ok((w, h)) => (w as i32, h as i32),
        Err(_) => (
            (0.6 * size * text.chars().count() as f64) as i32,
            size as i32,
        ),
    }
}
