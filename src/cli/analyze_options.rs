//! `armlock analyze`'s grid and scan options from the command line, validated: a one-arm
//! design's grid (`--f-min`, `--f-max`, `--per-decade`), a two-arm design's scan (`--f-min`
//! its start, `--per-decade` its log steps; `--f-max` refused).

use super::analyze::Args;
use armlock::response::scan::ScanSettings;
use armlock::response::MarginSettings;
use armlock::Error;

/// The grid settings from the command line, validated.
pub(super) fn settings(args: &Args) -> Result<MarginSettings, Error> {
    let mut s = MarginSettings::default();
    let f_min = args.f_min.unwrap_or(s.grid.f_min);
    let f_max = args.f_max.unwrap_or(s.grid.f_max);
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if !ok(f_min) || !ok(f_max) || f_min >= f_max {
        return Err(Error::input(
            "--f-min/--f-max",
            format!("need finite 0 < f_min < f_max, got f_min = {f_min}, f_max = {f_max}"),
        ));
    }
    let per_decade = per_decade(args)?.unwrap_or(s.grid.points_per_decade);
    s.grid.f_min = f_min;
    s.grid.f_max = f_max;
    s.grid.points_per_decade = per_decade;
    Ok(s)
}

fn per_decade(args: &Args) -> Result<Option<usize>, Error> {
    match args.per_decade {
        Some(n) if !(1..=10_000).contains(&n) => Err(Error::input(
            "--per-decade",
            format!("need 1..=10000 points per decade, got {n}"),
        )),
        n => Ok(n),
    }
}

/// The scan settings of a two-arm design from the command line: `--f-min` is where it
/// starts, `--per-decade` its log steps; `--f-max` is refused.
pub(super) fn scan_settings(args: &Args) -> Result<ScanSettings, Error> {
    let mut s = ScanSettings::default();
    if let Some(f) = args.f_max {
        return Err(Error::input(
            "--f-max",
            format!(
                "{f}: a two-arm design's scan has no upper end to set: it runs until a bound \
                 on the loop's rational parts proves |L| < 1/2 at every higher frequency, \
                 which the Nyquist count needs (drop --f-max)"
            ),
        ));
    }
    if let Some(f) = args.f_min {
        if !(f.is_finite() && f > 0.0) {
            return Err(Error::input(
                "--f-min",
                format!("need a finite frequency > 0 Hz, got {f}"),
            ));
        }
        s.f_min = f;
    }
    if let Some(n) = per_decade(args)? {
        s.points_per_decade = n as f64;
    }
    Ok(s)
}
