//! Civil dates for the readers: proleptic Gregorian days (H. Hinnant's algorithms) and ISO
//! time stamps, and the GRACE GPS epoch.

/// Days from 1970-01-01 to the given proleptic Gregorian date (H. Hinnant's algorithm).
pub fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146097 + doe - 719468
}

/// The date for a day count from 1970-01-01.
pub fn civil_from_days(z: i64) -> (i64, i64, i64) {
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
pub fn iso_from_unix(secs: f64, scale: &str) -> String {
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
pub const GRACE_EPOCH_UNIX: f64 = 10957.5 * 86400.0;

/// Converts GRACE-FO `gps_time` (s since 2000-01-01 12:00:00 GPS) to ISO 8601 GPS time.
///
/// ```
/// use armlock::link::readers::gps_time_to_iso;
/// assert_eq!(gps_time_to_iso(738849600.0), "2023-06-01T00:00:00 GPS");
/// ```
pub fn gps_time_to_iso(gps_time: f64) -> String {
    iso_from_unix(GRACE_EPOCH_UNIX + gps_time, "GPS")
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
}
