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

use crate::{Error, Result};
use serde::Serialize;
use std::path::Path;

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
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let origin = path.display().to_string();
    read_str(&text, &origin, opts)
}

/// Reads ranging data from text; `origin` names it in errors (usually the file name).
pub fn read_str(text: &str, origin: &str, opts: &ReadOptions) -> Result<RangingData> {
    let format = match opts.format {
        Format::Auto => detect(text),
        f => f,
    };
    match format {
        Format::Shipped => read_shipped_csv(text, origin, opts),
        Format::L1b => read_l1b(text, origin, opts),
        _ => read_generic_csv(text, origin, opts),
    }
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
// Dates

/// Days from 1970-01-01 to the given proleptic Gregorian date (H. Hinnant's algorithm).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146097 + doe - 719468
}

/// The date for a day count from 1970-01-01.
fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719468;
    let era = z.div_euclid(146097);
    let doe = z - era * 146097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (
        if m <= 2 {
            yoe + era * 400 + 1
        } else {
            yoe + era * 400
        },
        m,
        d,
    )
}

/// ISO 8601 text for `secs` seconds after 1970-01-01T00:00:00 of the given time scale.
fn iso_from_unix(secs: f64, scale: &str) -> String {
    let day = (secs / 86400.0).floor();
    let sod = secs - day * 86400.0;
    let (y, m, d) = civil_from_days(day as i64);
    let h = (sod / 3600.0).floor();
    let mi = ((sod - h * 3600.0) / 60.0).floor();
    let s = sod - h * 3600.0 - mi * 60.0;
    let frac = if (s - s.round()).abs() < 1e-6 {
        format!("{:02}", s.round() as i64)
    } else {
        format!("{s:06.3}")
    };
    format!("{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}:{frac} {scale}")
}

/// Seconds from 1970-01-01 of the GPS-time epoch used by GRACE-FO L1B (2000-01-01 12:00:00).
const GRACE_EPOCH_UNIX: f64 = 10957.5 * 86400.0;

/// Converts GRACE-FO `gps_time` (s since 2000-01-01 12:00:00 GPS) to ISO 8601 GPS time.
///
/// ```
/// use armlock::link::readers::gps_time_to_iso;
/// assert_eq!(gps_time_to_iso(738849600.0), "2023-06-01T00:00:00 GPS");
/// ```
pub fn gps_time_to_iso(gps_time: f64) -> String {
    iso_from_unix(GRACE_EPOCH_UNIX + gps_time, "GPS")
}

// ---------------------------------------------------------------------------------------------
// Common checks

fn parse_num(s: &str, origin: &str, line: usize, what: &str) -> Result<f64> {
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

fn median(v: &[f64]) -> f64 {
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
fn check_times(t: &[f64], lines: &[usize], origin: &str, min: usize) -> Result<(f64, f64)> {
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

// ---------------------------------------------------------------------------------------------
// Shipped CSV

/// Reads the shipped day's layout: `D/M/YYYY,HH:MM:SS,range_m`, no header (GPS time).
pub fn read_shipped_csv(text: &str, origin: &str, opts: &ReadOptions) -> Result<RangingData> {
    let mut t_abs = Vec::new();
    let mut values = Vec::new();
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let ln = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = || format!("{origin}:{ln}");
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 3 {
            return Err(Error::input(
                at(),
                format!("{} fields, expected 3 (D/M/YYYY,HH:MM:SS,range_m)", f.len()),
            ));
        }
        let date: Vec<&str> = f[0].split('/').collect();
        let dmy: Option<Vec<i64>> = date.iter().map(|s| s.parse().ok()).collect();
        let (d, m, y) = match dmy.as_deref() {
            Some([d, m, y]) if (1..=31).contains(d) && (1..=12).contains(m) => (*d, *m, *y),
            _ => {
                return Err(Error::input(
                    at(),
                    format!("date is '{}', expected D/M/YYYY", f[0]),
                ))
            }
        };
        let hms: Vec<&str> = f[1].split(':').collect();
        let hms_v: Option<Vec<f64>> = hms.iter().map(|s| s.parse().ok()).collect();
        let (h, mi, s) = match hms_v.as_deref() {
            Some([h, mi, s])
                if (0.0..24.0).contains(h)
                    && (0.0..60.0).contains(mi)
                    && (0.0..61.0).contains(s) =>
            {
                (*h, *mi, *s)
            }
            _ => {
                return Err(Error::input(
                    at(),
                    format!("time is '{}', expected HH:MM:SS", f[1]),
                ))
            }
        };
        let r = parse_num(f[2], origin, ln, "range_m")?;
        t_abs.push(days_from_civil(y, m, d) as f64 * 86400.0 + h * 3600.0 + mi * 60.0 + s);
        values.push(r);
        lines.push(ln);
    }
    let (med, max) = check_times(&t_abs, &lines, origin, opts.min_samples)?;
    let t0 = t_abs[0];
    let n = values.len();
    Ok(RangingData {
        t_s: t_abs.iter().map(|t| t - t0).collect(),
        kind: Kind::Range,
        values,
        lines,
        source: origin.to_string(),
        start_time: Some(iso_from_unix(t0, "GPS")),
        report: ReaderReport {
            format: "GRACE range CSV (D/M/YYYY,HH:MM:SS,range_m)".into(),
            records: n,
            used: n,
            median_step_s: med,
            max_step_s: max,
            columns: vec![
                "date [D/M/YYYY]".into(),
                "time [HH:MM:SS]".into(),
                "range [m]".into(),
            ],
            ..Default::default()
        },
    })
}

// ---------------------------------------------------------------------------------------------
// Generic CSV

fn length_unit(u: &str) -> Option<f64> {
    match u {
        "m" => Some(1.0),
        "km" => Some(1e3),
        "mm" => Some(1e-3),
        "um" | "µm" => Some(1e-6),
        _ => None,
    }
}

fn time_unit(u: &str) -> Option<f64> {
    match u {
        "s" => Some(1.0),
        "ms" => Some(1e-3),
        "min" => Some(60.0),
        "h" => Some(3600.0),
        _ => None,
    }
}

/// Rate unit such as `m_s`, `m/s`, `km_s`.
fn rate_unit(u: &str) -> Option<f64> {
    let u = u.replace('/', "_");
    let (l, t) = u.split_once('_')?;
    Some(length_unit(l)? / time_unit(t)?)
}

#[derive(Clone, Copy, PartialEq)]
enum Role {
    Time,
    Range,
    Rate,
}

/// Splits a column name into its role and the unit text after the base name, if any.
fn classify(name: &str) -> Option<(Role, String)> {
    let n = name.trim().to_ascii_lowercase();
    let n = n
        .replace(" [", "_")
        .replace('[', "_")
        .replace(" (", "_")
        .replace('(', "_")
        .replace([']', ')'], "");
    for (base, role) in [
        ("range_rate", Role::Rate),
        ("rate", Role::Rate),
        ("range", Role::Range),
        ("time", Role::Time),
        ("t", Role::Time),
    ] {
        if n == base {
            return Some((role, String::new()));
        }
        if let Some(rest) = n.strip_prefix(base).and_then(|r| r.strip_prefix('_')) {
            if role == Role::Range && rest.starts_with("rate") {
                continue;
            }
            return Some((role, rest.to_string()));
        }
    }
    None
}

/// Reads a CSV with a header row naming a time column and a range or range-rate column.
///
/// Units come from the names (`time_s`, `range_km`, `range_rate_m_s`, `range [m]`) or from
/// [`ReadOptions::units`]. Lines starting with `#` are comments.
pub fn read_generic_csv(text: &str, origin: &str, opts: &ReadOptions) -> Result<RangingData> {
    let mut it = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hl, header) = it
        .next()
        .ok_or_else(|| Error::input(origin, "empty file, expected a CSV header row"))?;
    let hl = hl + 1;
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let find = |wanted: &Option<String>, role: Role, what: &str| -> Result<Option<usize>> {
        if let Some(w) = wanted {
            return names.iter().position(|n| n == w).map(Some).ok_or_else(|| {
                Error::input(
                    format!("{origin}:{hl}"),
                    format!(
                        "no {what} column named '{w}'; the header has: {}",
                        names.join(", ")
                    ),
                )
            });
        }
        Ok(names
            .iter()
            .position(|n| classify(n).is_some_and(|(r, _)| r == role)))
    };
    let time_i = find(&opts.time_col, Role::Time, "time")?.ok_or_else(|| {
        Error::input(
            format!("{origin}:{hl}"),
            format!(
                "no time column in the header ({}); expected a column like time_s, or --time-col",
                names.join(", ")
            ),
        )
    })?;
    let range_i = if opts.range_rate_col.is_some() {
        None
    } else {
        find(&opts.range_col, Role::Range, "range")?
    };
    let rate_i = if range_i.is_some() {
        None
    } else {
        find(&opts.range_rate_col, Role::Rate, "range-rate")?
    };
    let (val_i, kind) = match (range_i, rate_i) {
        (Some(i), _) => (i, Kind::Range),
        (None, Some(i)) => (i, Kind::RangeRate),
        (None, None) => {
            return Err(Error::input(
                format!("{origin}:{hl}"),
                format!(
                    "no range or range-rate column in the header ({}); expected e.g. range_m or \
                     range_rate_m_s, or --range-col / --range-rate-col",
                    names.join(", ")
                ),
            ))
        }
    };
    // Units: from the name's suffix, else from --units.
    let mut unit_opts: Vec<(Option<String>, String)> = Vec::new();
    if let Some(u) = &opts.units {
        for tok in u.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match tok.split_once('=') {
                Some((k, v)) => unit_opts.push((Some(k.trim().to_string()), v.trim().to_string())),
                None => unit_opts.push((None, tok.to_string())),
            }
        }
    }
    let unit_for = |i: usize, role: Role| -> Result<f64> {
        let suffix = classify(&names[i]).map(|(_, s)| s).unwrap_or_default();
        let key = match role {
            Role::Time => "time",
            Role::Range => "range",
            Role::Rate => "range_rate",
        };
        let given = unit_opts
            .iter()
            .find(|(k, _)| k.as_deref() == Some(key))
            .or_else(|| {
                (role != Role::Time)
                    .then(|| unit_opts.iter().find(|(k, _)| k.is_none()))
                    .flatten()
            })
            .map(|(_, v)| v.clone());
        let text = given.unwrap_or(suffix);
        let scale = match role {
            Role::Time => time_unit(&text),
            Role::Range => length_unit(&text),
            Role::Rate => rate_unit(&text).or_else(|| length_unit(&text)),
        };
        scale.ok_or_else(|| {
            Error::input(
                format!("{origin}:{hl}"),
                format!(
                    "column '{}' has no known unit ('{text}'); expected a name like {} or --units {key}=UNIT",
                    names[i],
                    match role {
                        Role::Time => "time_s",
                        Role::Range => "range_m",
                        Role::Rate => "range_rate_m_s",
                    }
                ),
            )
        })
    };
    let t_scale = unit_for(time_i, Role::Time)?;
    let v_scale = unit_for(
        val_i,
        if kind == Kind::Range {
            Role::Range
        } else {
            Role::Rate
        },
    )?;
    let mut t = Vec::new();
    let mut values = Vec::new();
    let mut lines = Vec::new();
    for (i, raw) in it {
        let ln = i + 1;
        let f: Vec<&str> = raw.split(',').collect();
        if f.len() != names.len() {
            return Err(Error::input(
                format!("{origin}:{ln}"),
                format!(
                    "{} fields, expected {} as in the header",
                    f.len(),
                    names.len()
                ),
            ));
        }
        t.push(parse_num(f[time_i], origin, ln, &names[time_i])? * t_scale);
        values.push(parse_num(f[val_i], origin, ln, &names[val_i])? * v_scale);
        lines.push(ln);
    }
    let (med, max) = check_times(&t, &lines, origin, opts.min_samples)?;
    let t0 = t[0];
    let n = t.len();
    Ok(RangingData {
        t_s: t.iter().map(|x| x - t0).collect(),
        kind,
        values,
        lines,
        source: origin.to_string(),
        start_time: None,
        report: ReaderReport {
            format: "CSV with header".into(),
            records: n,
            used: n,
            median_step_s: med,
            max_step_s: max,
            columns: names.clone(),
            notes: vec![format!(
                "time from column '{}', {} from column '{}'",
                names[time_i],
                if kind == Kind::Range {
                    "range"
                } else {
                    "range rate"
                },
                names[val_i]
            )],
            ..Default::default()
        },
    })
}

// ---------------------------------------------------------------------------------------------
// GRACE-FO L1B

/// One column of an L1B product, as its header describes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct L1bColumn {
    /// Variable name (`gps_time`, `biased_range`, ...).
    pub name: String,
    /// `long_name` from the header (empty if absent).
    pub long_name: String,
    /// `units` from the header.
    pub units: Option<String>,
    /// `comment` from the header (e.g. `3rd column`).
    pub comment: String,
    /// The header says "not defined" for this column (e.g. LRI1B's antenna-centre columns).
    pub defined: bool,
}

/// One described quality bit or bit range of an L1B `qualflg`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlagBit {
    /// First bit.
    pub first: u8,
    /// Last bit (same as `first` for one bit).
    pub last: u8,
    /// Meaning text (empty if the header gives none, e.g. LRI1B's `bits 1-5`).
    pub meaning: String,
    /// Classification.
    pub class: FlagClass,
}

/// A parsed L1B header: flat `path = value` entries (paths joined by `.`, list items as
/// `path[]`), the columns and the quality bits.
#[derive(Debug, Clone, PartialEq)]
pub struct L1bHeader {
    /// Every entry in file order: (`header.global_attributes.instrument`, `KBR`).
    pub entries: Vec<(String, String)>,
    /// Columns in file order.
    pub columns: Vec<L1bColumn>,
    /// Quality bits described in the `qualflg` variable's `flag_meanings`.
    pub flag_bits: Vec<FlagBit>,
    /// Line of `# End of YAML header`.
    pub end_line: usize,
}

impl L1bHeader {
    /// The value at a dotted path, e.g. `header.global_attributes.instrument`.
    pub fn get(&self, path: &str) -> Option<&str> {
        self.entries
            .iter()
            .find(|(k, _)| k == path)
            .map(|(_, v)| v.as_str())
    }

    /// Index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }
}

/// A parsed L1B product: header and records.
#[derive(Debug, Clone, PartialEq)]
pub struct L1bFile {
    /// The header.
    pub header: L1bHeader,
    /// Numeric value of every column for every record, `data[column][record]` (the `qualflg`
    /// column holds the flag byte's value).
    pub data: Vec<Vec<f64>>,
    /// Quality flag byte of every record (bit 0 = rightmost character), 0 if no `qualflg`.
    pub qualflg: Vec<u8>,
    /// File line of every record.
    pub lines: Vec<usize>,
}

const END_MARK: &str = "# End of YAML header";

fn classify_flag(meaning: &str) -> FlagClass {
    let m = meaning.to_ascii_lowercase();
    if m.contains("phase break") {
        FlagClass::PhaseBreak
    } else if m.contains("interpolated data point") {
        FlagClass::Interpolated
    } else {
        FlagClass::Other
    }
}

/// Parses `bit 0 = Phase break` / `bits 3-4 = Not defined` / `bits 1-5`.
fn parse_flag_meaning(s: &str) -> Option<FlagBit> {
    let (bits, meaning) = match s.split_once('=') {
        Some((b, m)) => (b.trim(), m.trim()),
        None => (s.trim(), ""),
    };
    let nums = bits
        .strip_prefix("bits")
        .or_else(|| bits.strip_prefix("bit"))?
        .trim();
    let (a, b) = match nums.split_once('-') {
        Some((a, b)) => (a.trim().parse().ok()?, b.trim().parse().ok()?),
        None => {
            let a = nums.parse().ok()?;
            (a, a)
        }
    };
    if a > b || b > 7 {
        return None;
    }
    Some(FlagBit {
        first: a,
        last: b,
        meaning: meaning.to_string(),
        class: classify_flag(meaning),
    })
}

fn ordinal(s: &str) -> Option<usize> {
    // "3rd column" -> 3
    let w = s.split_whitespace().next()?;
    let digits: String = w.chars().take_while(|c| c.is_ascii_digit()).collect();
    if s.contains("column") {
        digits.parse().ok()
    } else {
        None
    }
}

fn unquote(s: &str) -> String {
    let s = s.trim();
    if s.len() >= 2
        && ((s.starts_with('"') && s.ends_with('"')) || (s.starts_with('\'') && s.ends_with('\'')))
    {
        s[1..s.len() - 1].to_string()
    } else {
        s.to_string()
    }
}

/// Parses the YAML header of an L1B product (a tolerant, line-based reader for the subset these
/// files use: nested `key:` maps, `key: value`, `- item` lists and `- name:` list maps).
/// Returns the header and the index of the first line after it.
pub fn parse_l1b_header(text: &str, origin: &str) -> Result<(L1bHeader, usize)> {
    let mut entries: Vec<(String, String)> = Vec::new();
    let mut stack: Vec<(usize, String)> = Vec::new();
    let mut var_order: Vec<(String, usize)> = Vec::new(); // (name, header line)
    let mut end_line = None;
    let mut n_lines = 0;
    for (i, raw) in text.lines().enumerate() {
        n_lines = i + 1;
        if raw.trim_end() == END_MARK || raw.trim().starts_with(END_MARK) {
            end_line = Some(i + 1);
            break;
        }
        if raw.trim().is_empty() || raw.trim_start().starts_with('#') {
            continue;
        }
        let indent = raw.len() - raw.trim_start_matches(' ').len();
        let content = raw.trim();
        while stack.last().is_some_and(|(ind, _)| *ind >= indent) {
            stack.pop();
        }
        let path = |stack: &Vec<(usize, String)>| {
            stack
                .iter()
                .map(|(_, k)| k.as_str())
                .collect::<Vec<_>>()
                .join(".")
        };
        let join = |p: &str, k: &str| {
            if p.is_empty() {
                k.to_string()
            } else {
                format!("{p}.{k}")
            }
        };
        if let Some(item) = content
            .strip_prefix("- ")
            .or((content == "-").then_some(""))
        {
            let item = item.trim();
            if let Some(name) = item.strip_suffix(':').filter(|n| !n.contains(": ")) {
                // A list of maps: `- gps_time:`.
                let p = path(&stack);
                if p.ends_with("variables") {
                    var_order.push((name.to_string(), i + 1));
                }
                entries.push((join(&p, name), String::new()));
                stack.push((indent, name.to_string()));
            } else {
                entries.push((format!("{}[]", path(&stack)), unquote(item)));
            }
        } else if let Some(key) = content.strip_suffix(':') {
            entries.push((join(&path(&stack), key), String::new()));
            stack.push((indent, key.to_string()));
        } else if let Some((k, v)) = content.split_once(": ") {
            entries.push((join(&path(&stack), k.trim()), unquote(v)));
        } else {
            // Tolerated: a line this subset does not describe (kept as a note-free entry).
            entries.push((format!("{}[?]", path(&stack)), content.to_string()));
        }
    }
    let end_line = end_line.ok_or_else(|| {
        Error::input(
            format!("{origin}:{n_lines}"),
            format!("truncated header: no '{END_MARK}' line (expected the YAML header of a GRACE-FO L1B product to end with it)"),
        )
    })?;
    if var_order.is_empty() {
        return Err(Error::input(
            format!("{origin}:{end_line}"),
            "the header has no 'variables' section (expected '- name:' entries naming the columns)",
        ));
    }
    let get = |p: &str| entries.iter().find(|(k, _)| k == p).map(|(_, v)| v.clone());
    // Columns: header order, checked against "Nth column" comments where present.
    let mut columns: Vec<Option<L1bColumn>> = vec![None; var_order.len()];
    for (pos, (name, hline)) in var_order.iter().enumerate() {
        let base = var_order_path(&entries, name);
        let comment = get(&format!("{base}.comment")).unwrap_or_default();
        let long_name = get(&format!("{base}.long_name")).unwrap_or_default();
        let units = get(&format!("{base}.units"));
        let idx = match ordinal(&comment) {
            Some(k) if k >= 1 && k <= var_order.len() => k - 1,
            Some(_) => {
                return Err(Error::input(
                    format!("{origin}:{hline}"),
                    format!(
                        "variable '{name}' says '{comment}', but the header has {} variables",
                        var_order.len()
                    ),
                ))
            }
            None => pos,
        };
        if columns[idx].is_some() {
            return Err(Error::input(
                format!("{origin}:{hline}"),
                format!(
                    "variable '{name}' claims column {} twice ('{comment}')",
                    idx + 1
                ),
            ));
        }
        let defined = !long_name.trim().eq_ignore_ascii_case("not defined");
        columns[idx] = Some(L1bColumn {
            name: name.clone(),
            long_name,
            units,
            comment,
            defined,
        });
    }
    let columns: Vec<L1bColumn> = columns.into_iter().flatten().collect();
    // Quality bits.
    let mut flag_bits = Vec::new();
    if let Some(q) = columns.iter().find(|c| c.name == "qualflg") {
        let base = var_order_path(&entries, &q.name);
        let key = format!("{base}.flag_meanings[]");
        for (_, v) in entries.iter().filter(|(k, _)| *k == key) {
            if let Some(b) = parse_flag_meaning(v) {
                flag_bits.push(b);
            }
        }
    }
    Ok((
        L1bHeader {
            entries,
            columns,
            flag_bits,
            end_line,
        },
        end_line,
    ))
}

fn var_order_path(entries: &[(String, String)], name: &str) -> String {
    entries
        .iter()
        .map(|(k, _)| k)
        .find(|k| k.ends_with(&format!("variables.{name}")))
        .cloned()
        .unwrap_or_else(|| format!("header.variables.{name}"))
}

fn parse_flag_string(s: &str) -> Option<u8> {
    if s.is_empty() || s.len() > 8 || !s.chars().all(|c| c == '0' || c == '1') {
        return None;
    }
    u8::from_str_radix(s, 2).ok()
}

/// Parses a whole GRACE-FO L1B RL04 ASCII product (header and records).
pub fn parse_l1b(text: &str, origin: &str) -> Result<L1bFile> {
    let (header, end) = parse_l1b_header(text, origin)?;
    let nc = header.columns.len();
    let q_i = header.column("qualflg");
    let names: Vec<&str> = header.columns.iter().map(|c| c.name.as_str()).collect();
    let mut data = vec![Vec::new(); nc];
    let mut qualflg = Vec::new();
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate().skip(end) {
        let ln = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != nc {
            return Err(Error::input(
                format!("{origin}:{ln}"),
                format!(
                    "{} fields, expected {nc} as named in the header ({})",
                    f.len(),
                    names.join(" ")
                ),
            ));
        }
        let mut q = 0u8;
        for (c, s) in f.iter().enumerate() {
            if Some(c) == q_i {
                q = parse_flag_string(s).ok_or_else(|| {
                    Error::input(
                        format!("{origin}:{ln}"),
                        format!(
                            "qualflg is '{s}', expected an 8-character bit string like 00000000"
                        ),
                    )
                })?;
                data[c].push(q as f64);
            } else {
                data[c].push(parse_num(s, origin, ln, names[c])?);
            }
        }
        qualflg.push(q);
        lines.push(ln);
    }
    Ok(L1bFile {
        header,
        data,
        qualflg,
        lines,
    })
}

/// Reads an L1B product as ranging data (`biased_range` or `range_rate`, see
/// [`ReadOptions::l1b_quantity`]), with flag report and optional rejection.
pub fn read_l1b(text: &str, origin: &str, opts: &ReadOptions) -> Result<RangingData> {
    let f = parse_l1b(text, origin)?;
    let h = &f.header;
    let need = |name: &str| {
        h.column(name).ok_or_else(|| {
            Error::input(
                format!("{origin}:{}", h.end_line),
                format!("the header names no '{name}' column (expected GRACE-FO L1B KBR1B/LRI1B variables)"),
            )
        })
    };
    let ti = need("gps_time")?;
    let (vi, kind) = match opts.l1b_quantity {
        L1bQuantity::Range => (need("biased_range")?, Kind::Range),
        L1bQuantity::RangeRate => (need("range_rate")?, Kind::RangeRate),
    };
    // Flag report: every described bit, plus set bits the header does not describe.
    let mut flags = Vec::new();
    let mut reject_mask = 0u8;
    for bit in 0..8u8 {
        let desc = h
            .flag_bits
            .iter()
            .find(|b| (b.first..=b.last).contains(&bit));
        let count = f.qualflg.iter().filter(|q| *q & (1 << bit) != 0).count();
        if desc.is_none() && count == 0 {
            continue;
        }
        let first_line = f
            .qualflg
            .iter()
            .position(|q| q & (1 << bit) != 0)
            .map(|i| f.lines[i]);
        let (meaning, class) = match desc {
            Some(d) if !d.meaning.is_empty() => (d.meaning.clone(), d.class),
            _ => ("(not described)".to_string(), FlagClass::Other),
        };
        if class != FlagClass::Other {
            reject_mask |= 1 << bit;
        }
        flags.push(FlagSummary {
            bit,
            meaning,
            class,
            count,
            first_line,
        });
    }
    let records = f.lines.len();
    let keep: Vec<bool> = f
        .qualflg
        .iter()
        .map(|q| opts.flagged == FlagPolicy::Use || q & reject_mask == 0)
        .collect();
    let pick = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(x, _)| *x)
            .collect()
    };
    let gps = pick(&f.data[ti]);
    let values = pick(&f.data[vi]);
    let lines: Vec<usize> = f
        .lines
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(l, _)| *l)
        .collect();
    let rejected = records - gps.len();
    let (med, max) = check_times(&gps, &lines, origin, opts.min_samples).map_err(|e| {
        if rejected > 0 {
            match e {
                Error::Input { origin, message } => Error::input(
                    origin,
                    format!(
                        "{message} ({rejected} flagged records were rejected by the flag policy)"
                    ),
                ),
                e => e,
            }
        } else {
            e
        }
    })?;
    let mut notes = Vec::new();
    if let Some(n) = h.get("header.dimensions.num_records") {
        if n.trim().parse::<usize>().ok() != Some(records) {
            notes.push(format!(
                "header says num_records {n}, the file holds {records} records (a cut file?)"
            ));
        }
    }
    if let Some(e) = h.get("header.non-standard_attributes.epoch_time") {
        if !e.starts_with("2000-01-01T12:00:00") {
            notes.push(format!(
                "header epoch_time is {e}; gps_time was read as seconds since 2000-01-01 12:00:00 GPS"
            ));
        }
    }
    let undefined: Vec<&str> = h
        .columns
        .iter()
        .filter(|c| !c.defined)
        .map(|c| c.name.as_str())
        .collect();
    if !undefined.is_empty() {
        notes.push(format!(
            "columns not defined by the header: {}",
            undefined.join(", ")
        ));
    }
    notes.push(format!(
        "{} from '{}' (no light-time or antenna-centre corrections applied)",
        if kind == Kind::Range {
            "range"
        } else {
            "range rate"
        },
        h.columns[vi].name
    ));
    let product = h
        .get("header.global_attributes.title")
        .map(str::to_string)
        .unwrap_or_else(|| "GRACE-FO Level-1B".to_string());
    let g0 = gps[0];
    Ok(RangingData {
        t_s: gps.iter().map(|g| g - g0).collect(),
        kind,
        values,
        lines,
        source: origin.to_string(),
        start_time: Some(gps_time_to_iso(g0)),
        report: ReaderReport {
            format: format!("{product} (L1B RL04 ASCII)"),
            records,
            used: records - rejected,
            median_step_s: med,
            max_step_s: max,
            columns: h
                .columns
                .iter()
                .map(|c| match &c.units {
                    Some(u) => format!("{} [{u}]", c.name),
                    None => c.name.clone(),
                })
                .collect(),
            flags,
            rejected,
            notes,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_round_trip() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 1, 1), 10957);
        for z in [-1000, 0, 10957, 19509, 20000] {
            let (y, m, d) = civil_from_days(z);
            assert_eq!(days_from_civil(y, m, d), z);
        }
        assert_eq!(gps_time_to_iso(0.0), "2000-01-01T12:00:00 GPS");
    }

    #[test]
    fn flag_meanings() {
        let b = parse_flag_meaning("bits 3-4 = Not defined").unwrap();
        assert_eq!((b.first, b.last, b.class), (3, 4, FlagClass::Other));
        let b = parse_flag_meaning("bit 0 = Phase break").unwrap();
        assert_eq!(b.class, FlagClass::PhaseBreak);
        let b = parse_flag_meaning("bits 1-5").unwrap();
        assert_eq!((b.first, b.last, b.meaning.as_str()), (1, 5, ""));
        assert_eq!(parse_flag_string("00000101"), Some(5));
        assert_eq!(parse_flag_string("0000010x"), None);
    }

    #[test]
    fn column_names() {
        assert!(matches!(classify("range_rate_m_s"), Some((Role::Rate, u)) if u == "m_s"));
        assert!(matches!(classify("range_km"), Some((Role::Range, u)) if u == "km"));
        assert!(matches!(classify("time [s]"), Some((Role::Time, u)) if u == "s"));
        assert_eq!(rate_unit("km_s"), Some(1e3));
    }
}
