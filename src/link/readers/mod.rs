//! Readers for inter-satellite ranging data.
//!
//! Three formats, all read into one [`RangingData`]:
//! - the shipped GRACE day (`D/M/YYYY,HH:MM:SS,range_m`, no header), see [`read_shipped_csv`];
//! - a generic CSV with a header naming a time column and a range or range-rate column, with
//!   units in the names (`time_s`, `range_m`, `range_km`, `range_rate_m_s`, ...) or given by
//!   [`ReadOptions`], see [`read_generic_csv`];
//! - GRACE-FO Level-1B RL04 ASCII products (KBR1B, LRI1B), see [`parse_l1b`] and [`read_l1b`]:
//!   a YAML header up to `# End of YAML header` (read by a small line-based parser), the
//!   column list taken from the header's `variables` section, `gps_time` converted, quality
//!   flags decoded with the bit meanings taken from the header.
//!
//! Every error is an [`Error::Input`] whose origin is `file:line` and whose message says what
//! was found and what was expected. Times must increase strictly; a step larger than 1.5 times
//! the median step is a gap (an error: the chain needs uniform data); non-finite numbers and
//! too-short data are errors too.
//!
//! **Limits and repairs** (docs/limits.md): a file above [`MAX_FILE_BYTES`] or with more than
//! [`MAX_RECORDS`] lines is refused before it is parsed; a UTF-8 byte-order mark is skipped;
//! a last record with no line end that is shorter than the record before it (a truncated
//! file) is dropped with a note naming its line; ranges beyond [`MAX_RANGE_M`] and range rates
//! of light speed or more are errors naming the line and the value.

//!
//! One file per format ([`shipped_csv`], [`generic_csv`], [`l1b`]) and the civil-date helpers
//! ([`time`]); this module holds the shared types, format detection and the checks every
//! reader applies. A new format is a new file here plus a branch in [`read_str`] and [`detect`].

mod generic_csv;
mod l1b;
mod shipped_csv;
pub mod time;

pub use generic_csv::read_generic_csv;
pub use l1b::{parse_l1b, parse_l1b_header, read_l1b, FlagBit, L1bColumn, L1bFile, L1bHeader};
pub use shipped_csv::read_shipped_csv;
pub use time::gps_time_to_iso;

use crate::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// The largest ranging file read (bytes): a month of 1 s records is about 100 MB.
pub const MAX_FILE_BYTES: u64 = 256 << 20;
/// The most lines a ranging text may have.
pub const MAX_RECORDS: usize = 10_000_000;
/// The largest inter-satellite range accepted (m): LISA's arms are 2.5e9 m.
pub const MAX_RANGE_M: f64 = 1e10;
/// Light speed (m/s): no range rate reaches it.
pub const LIGHT_SPEED_M_S: f64 = 299_792_458.0;

/// `text` without a leading UTF-8 byte-order mark (editors on Windows write one).
pub(super) fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// What the value column of a [`RangingData`] holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Kind {
    /// Inter-satellite range (m).
    Range,
    /// Range rate (m/s).
    RangeRate,
}

/// What to do with L1B records flagged as interpolated or as phase breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum FlagPolicy {
    /// Keep them (they are still reported).
    #[default]
    Use,
    /// Drop them. A dropped record inside the data leaves a gap, which is then an error.
    Reject,
}

/// Input format; [`Format::Auto`] looks at the file's first line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Format {
    /// `header:` → L1B; `D/M/YYYY,...` → shipped CSV; otherwise generic CSV.
    #[default]
    Auto,
    /// The shipped day's CSV layout.
    Shipped,
    /// A generic CSV with a header.
    Csv,
    /// GRACE-FO Level-1B RL04 ASCII.
    L1b,
}

/// Which L1B quantity to take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum L1bQuantity {
    /// `biased_range` (m), finite-differenced by the chain like the paper's.
    #[default]
    Range,
    /// `range_rate` (m/s), used directly.
    RangeRate,
}

/// Options for the readers. `Default` reads any supported file with units from its header.
#[derive(Debug, Clone)]
pub struct ReadOptions {
    /// Input format.
    pub format: Format,
    /// Generic CSV: name of the time column (default: the column named `time*` or `t_*`).
    pub time_col: Option<String>,
    /// Generic CSV: name of the range column.
    pub range_col: Option<String>,
    /// Generic CSV: name of the range-rate column.
    pub range_rate_col: Option<String>,
    /// Generic CSV: units for columns whose names carry none: `km` (the value column's length
    /// unit) or `time=s,range=km,range_rate=m/s`. Length units: m, km, mm, um; time: s, ms,
    /// min, h.
    pub units: Option<String>,
    /// L1B: flagged records kept or dropped.
    pub flagged: FlagPolicy,
    /// L1B: range or range rate.
    pub l1b_quantity: L1bQuantity,
    /// Fewest samples accepted (at least 4: a finite difference and a cubic spline).
    pub min_samples: usize,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            format: Format::Auto,
            time_col: None,
            range_col: None,
            range_rate_col: None,
            units: None,
            flagged: FlagPolicy::Use,
            l1b_quantity: L1bQuantity::Range,
            min_samples: 4,
        }
    }
}

/// How one L1B quality bit is classified (from its meaning in the header).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FlagClass {
    /// "Phase break".
    PhaseBreak,
    /// "Interpolated data point ...".
    Interpolated,
    /// Anything else (reported, never rejected).
    Other,
}

/// Count of records with one quality bit set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlagSummary {
    /// Bit number (0 = rightmost character).
    pub bit: u8,
    /// Meaning from the header (`"(not described)"` if the header has none).
    pub meaning: String,
    /// Classification used by [`FlagPolicy`].
    pub class: FlagClass,
    /// Records with this bit set.
    pub count: usize,
    /// File line of the first such record.
    pub first_line: Option<usize>,
}

/// What a reader found: format, columns, sampling, flags, anything worth telling the user.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ReaderReport {
    /// Format name.
    pub format: String,
    /// Data records read.
    pub records: usize,
    /// Records used (after flag rejection).
    pub used: usize,
    /// Median time step (s).
    pub median_step_s: f64,
    /// Largest time step (s).
    pub max_step_s: f64,
    /// Columns of the file, `name [unit]`, in file order.
    pub columns: Vec<String>,
    /// L1B quality-bit counts (only bits that are set somewhere or described).
    pub flags: Vec<FlagSummary>,
    /// Records dropped by [`FlagPolicy::Reject`].
    pub rejected: usize,
    /// Remarks (header/record mismatches, choices made).
    pub notes: Vec<String>,
}

/// Ranging data as read, on its own time axis.
#[derive(Debug, Clone, PartialEq)]
pub struct RangingData {
    /// Seconds from the first record.
    pub t_s: Vec<f64>,
    /// What `values` holds.
    pub kind: Kind,
    /// Range (m) or range rate (m/s).
    pub values: Vec<f64>,
    /// File line of each sample (1-based), for error messages.
    pub lines: Vec<usize>,
    /// File name or "embedded ...".
    pub source: String,
    /// Date and time of the first record, ISO 8601 with its time scale (e.g. `... GPS`), if
    /// the file says.
    pub start_time: Option<String>,
    /// What the reader found.
    pub report: ReaderReport,
}

/// Reads a ranging file of any supported format.
pub fn read_file(path: &Path, opts: &ReadOptions) -> Result<RangingData> {
    let size = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    if size > MAX_FILE_BYTES {
        return Err(Error::input(
            path.display().to_string(),
            format!(
                "{size} bytes, more than the {MAX_FILE_BYTES} bytes a ranging file may have: \
                 split it into shorter spans"
            ),
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let origin = path.display().to_string();
    read_str(&text, &origin, opts)
}

/// Reads ranging data from text; `origin` names it in errors (usually the file name).
pub fn read_str(text: &str, origin: &str, opts: &ReadOptions) -> Result<RangingData> {
    let text = strip_bom(text);
    let lines = text.bytes().filter(|&b| b == b'\n').count() + 1;
    if lines > MAX_RECORDS {
        return Err(Error::input(
            origin,
            format!(
                "{lines} lines, more than the {MAX_RECORDS} records a ranging file may have: \
                 split it into shorter spans"
            ),
        ));
    }
    let format = match opts.format {
        Format::Auto => detect(text),
        f => f,
    };
    let read = |text: &str| -> Result<RangingData> {
        let data = match format {
            Format::Shipped => read_shipped_csv(text, origin, opts),
            Format::L1b => read_l1b(text, origin, opts),
            _ => read_generic_csv(text, origin, opts),
        }?;
        check_values(&data, origin)?;
        Ok(data)
    };
    // A file that fails names its own line (a last record missing fields is rejected there);
    // one that reads but whose last record looks cut short is read again without it.
    let data = read(text)?;
    if let Some((keep, line, prev)) = truncated_last(text) {
        if let Ok(mut d) = read(keep) {
            d.report.notes.push(format!(
                "line {line}: the last record has no line end and is shorter than line {prev} \
                 (a truncated file?): dropped"
            ));
            return Ok(d);
        }
    }
    Ok(data)
}

/// A truncated last record: if `text` does not end with a line end and its last data line
/// has fewer fields than the line before it, or a shorter last field, returns the text
/// without that line, its line number and the previous line's (1-based).
fn truncated_last(text: &str) -> Option<(&str, usize, usize)> {
    if text.is_empty() || text.ends_with('\n') {
        return None;
    }
    let cut = text.rfind('\n')? + 1;
    let last = text[cut..].trim();
    if last.is_empty() || last.starts_with('#') {
        return None;
    }
    let before = &text[..cut];
    let n_last = before.matches('\n').count() + 1;
    let (i_prev, prev) = before
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .last()?;
    let fields = |l: &str| -> Vec<String> {
        l.trim()
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect()
    };
    let (fl, fp) = (fields(last), fields(prev));
    let short = fl.len() < fp.len()
        || (fl.len() == fp.len() && fl.last().map(String::len) < fp.last().map(String::len));
    short.then_some((before, n_last, i_prev + 1))
}

/// Ranges within [`MAX_RANGE_M`], range rates below light speed, each error naming the line.
fn check_values(d: &RangingData, origin: &str) -> Result<()> {
    let (limit, what) = match d.kind {
        Kind::Range => (MAX_RANGE_M, "range"),
        Kind::RangeRate => (LIGHT_SPEED_M_S, "range rate"),
    };
    if let Some(i) = d.values.iter().position(|v| v.abs() >= limit) {
        let unit = if d.kind == Kind::Range { "m" } else { "m/s" };
        return Err(Error::input(
            format!("{origin}:{}", d.lines[i]),
            format!(
                "{what} {:e} {unit} is not physical: expected |{what}| < {limit:e} {unit}",
                d.values[i]
            ),
        ));
    }
    Ok(())
}

fn detect(text: &str) -> Format {
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("");
    if first.starts_with("header:") || first.starts_with("# ") && text.contains("YAML header") {
        return Format::L1b;
    }
    let field = first.split(',').next().unwrap_or("");
    if field.split('/').count() == 3 && field.chars().all(|c| c.is_ascii_digit() || c == '/') {
        Format::Shipped
    } else {
        Format::Csv
    }
}

// ---------------------------------------------------------------------------------------------
// Common checks

pub(super) fn parse_num(s: &str, origin: &str, line: usize, what: &str) -> Result<f64> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(Error::input(
            format!("{origin}:{line}"),
            format!("{what} is '{}', expected a finite number", s.trim()),
        )),
        Err(_) => Err(Error::input(
            format!("{origin}:{line}"),
            format!("{what} is '{}', expected a number", s.trim()),
        )),
    }
}

pub(super) fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Checks times: enough samples, strictly increasing, no gap above 1.5 median steps.
/// Returns (median step, max step).
pub(super) fn check_times(
    t: &[f64],
    lines: &[usize],
    origin: &str,
    min: usize,
) -> Result<(f64, f64)> {
    let min = min.max(4);
    if t.len() < min {
        let at = lines
            .last()
            .map(|l| format!("{origin}:{l}"))
            .unwrap_or_else(|| origin.to_string());
        return Err(Error::input(
            at,
            format!(
                "too short: {} samples, the Doppler chain needs at least {min}",
                t.len()
            ),
        ));
    }
    let mut steps = Vec::with_capacity(t.len() - 1);
    for i in 1..t.len() {
        let d = t[i] - t[i - 1];
        if d == 0.0 {
            return Err(Error::input(
                format!("{origin}:{}", lines[i]),
                format!(
                    "duplicated time: the same time as line {} (expected strictly increasing times)",
                    lines[i - 1]
                ),
            ));
        }
        if d < 0.0 {
            return Err(Error::input(
                format!("{origin}:{}", lines[i]),
                format!(
                    "time goes backwards by {:.6} s from line {} (expected strictly increasing times)",
                    -d,
                    lines[i - 1]
                ),
            ));
        }
        steps.push(d);
    }
    let med = median(&steps);
    let mut max: f64 = 0.0;
    for (i, &d) in steps.iter().enumerate() {
        if d > 1.5 * med {
            return Err(Error::input(
                format!("{origin}:{}", lines[i + 1]),
                format!(
                    "gap: {d} s since line {} (the median step is {med} s; steps above 1.5x the \
                     median are gaps, and the Doppler chain needs gap-free data)",
                    lines[i]
                ),
            ));
        }
        max = max.max(d);
    }
    Ok((med, max))
}
