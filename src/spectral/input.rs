//! Text inputs of `armlock asd`: CSV with a header naming the columns, and plain text with
//! one number per line. In the library (not the CLI) so that the fuzz tests reach them; every
//! failure names the file and line and what was expected.

use crate::{Error, Result};

/// Largest text input read (bytes): memory stays a small multiple of this.
pub const MAX_TEXT_BYTES: u64 = 1 << 30;

/// Whether a column name is the time axis (skipped unless asked for by name).
pub fn is_time(name: &str) -> bool {
    matches!(name, "t" | "time" | "t_s" | "time_s")
}

/// Picks the requested `channels` from `available` (all but the time column if none are
/// requested); `origin` names the file in errors.
pub fn pick(origin: &str, available: &[String], channels: &[String]) -> Result<Vec<String>> {
    if channels.is_empty() {
        let v: Vec<String> = available.iter().filter(|c| !is_time(c)).cloned().collect();
        if v.is_empty() {
            return Err(Error::input(
                origin,
                "no data channels (only a time column)",
            ));
        }
        return Ok(v);
    }
    for c in channels {
        if !available.contains(c) {
            return Err(Error::input(
                origin,
                format!(
                    "unknown channel `{}`: available {}",
                    crate::io::sanitize(c),
                    crate::io::sanitize(&available.join(", "))
                ),
            ));
        }
    }
    Ok(channels.to_vec())
}

/// Reads a file's text, refusing files over [`MAX_TEXT_BYTES`] and dropping a UTF-8 BOM.
pub fn read_text_file(path: &std::path::Path) -> Result<String> {
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    if len > MAX_TEXT_BYTES {
        return Err(Error::input(
            path.display().to_string(),
            format!("{len} bytes: text inputs are limited to {MAX_TEXT_BYTES} bytes (use .npy)"),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::input(
            path.display().to_string(),
            format!(
                "not UTF-8 text (byte {}): expected CSV or one number per line",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(t) => t.to_string(),
        None => text,
    })
}

/// The chosen columns of a CSV text (header first, `#` comments): `(name, values)` pairs.
pub fn parse_csv(text: &str, origin: &str, channels: &[String]) -> Result<Vec<(String, Vec<f64>)>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| Error::input(format!("{origin}:1"), format!("bad header: {e}")))?
        .iter()
        .map(|s| s.to_string())
        .collect();
    let chosen = pick(origin, &header, channels)?;
    let idx: Vec<usize> = chosen
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap_or(0))
        .collect();
    let mut cols = vec![Vec::new(); idx.len()];
    let mut rec = csv::StringRecord::new();
    loop {
        // Lines counted from the record's byte offset: the reader's own line count and the
        // record count both leave out comment lines.
        let more = rd.read_record(&mut rec).map_err(|e| {
            let line = e.position().map_or(0, |p| line_at(text, p.byte()));
            Error::input(
                format!("{origin}:{line}"),
                crate::io::sanitize(&e.to_string()),
            )
        })?;
        if !more {
            break;
        }
        for (k, &i) in idx.iter().enumerate() {
            let cell = rec.get(i).unwrap_or("");
            let v: f64 = cell.parse().map_err(|_| {
                // The line only on failure: counting line ends from the start of the text
                // for every record made reading quadratic (22 000 rows took 10 s).
                let line = rec.position().map_or(0, |p| line_at(text, p.byte()));
                Error::input(
                    format!("{origin}:{line}"),
                    format!(
                        "column `{}`: `{}` is not a number",
                        crate::io::sanitize(&chosen[k]),
                        crate::io::sanitize(cell)
                    ),
                )
            })?;
            cols[k].push(v);
        }
    }
    Ok(chosen.into_iter().zip(cols).collect())
}

/// The 1-based line of the record at byte `at` of `text` (`\n`, `\r\n` or a lone `\r` end
/// a line). The reader reports a record after comment lines at the first comment's offset,
/// so comment lines there are stepped over.
fn line_at(text: &str, at: u64) -> usize {
    let b = text.as_bytes();
    let mut at = (at as usize).min(b.len());
    let mut line = 1 + count_ends(&b[..at]);
    while b.get(at) == Some(&b'#') {
        match b[at..].iter().position(|&c| c == b'\n' || c == b'\r') {
            Some(k) => {
                at += k + 1;
                if b[at - 1] == b'\r' && b.get(at) == Some(&b'\n') {
                    at += 1;
                }
                line += 1;
            }
            None => break,
        }
    }
    line
}

/// Line ends in `b`: `\n`, `\r\n` (once) and lone `\r`.
fn count_ends(b: &[u8]) -> usize {
    let lone_cr = b
        .windows(2)
        .filter(|w| w[0] == b'\r' && w[1] != b'\n')
        .count()
        + usize::from(b.last() == Some(&b'\r'));
    b.iter().filter(|&&c| c == b'\n').count() + lone_cr
}

/// One number per line (blank lines and `#` comments skipped).
pub fn parse_lines(text: &str, origin: &str) -> Result<Vec<f64>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut x = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let v: f64 = l.parse().map_err(|_| {
            Error::input(
                format!("{origin}:{}", i + 1),
                format!(
                    "`{}` is not a number: expected one value per line",
                    crate::io::sanitize(l)
                ),
            )
        })?;
        x.push(v);
    }
    Ok(x)
}
