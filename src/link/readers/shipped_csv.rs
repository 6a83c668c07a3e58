//! The shipped GRACE day's layout: `D/M/YYYY,HH:MM:SS,range_m`, no header (GPS time).

use super::time::{days_from_civil, iso_from_unix};
use super::{check_times, parse_num, strip_bom, Kind, RangingData, ReadOptions, ReaderReport};
use crate::{Error, Result};

/// Reads the shipped day's layout: `D/M/YYYY,HH:MM:SS,range_m`, no header (GPS time).
pub fn read_shipped_csv(text: &str, origin: &str, opts: &ReadOptions) -> Result<RangingData> {
    let text = strip_bom(text);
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
