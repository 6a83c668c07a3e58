//! Generic CSV: a header naming a time column and a range or range-rate column, units in
//! the names or given by [`ReadOptions`].

use super::{check_times, parse_num, Kind, RangingData, ReadOptions, ReaderReport};
use crate::{Error, Result};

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
    let text = super::strip_bom(text);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names() {
        assert!(matches!(classify("range_rate_m_s"), Some((Role::Rate, u)) if u == "m_s"));
        assert!(matches!(classify("range_km"), Some((Role::Range, u)) if u == "km"));
        assert!(matches!(classify("time [s]"), Some((Role::Time, u)) if u == "s"));
        assert_eq!(rate_unit("km_s"), Some(1e3));
    }
}
