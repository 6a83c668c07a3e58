//! One flat record of a design's frequency-domain figures of merit ([`Metrics`]), computed
//! cheaply enough for sweeps and the tuner (a few milliseconds for grace-fo):
//!
//! - a coarser grid than `analyze`'s (40 points per decade instead of 200) made dense only
//!   around the arm nulls where the loop can still cross unity (`2 |G| >= 0.1`; above that
//!   `|L| < 0.1` and no crossing or enhancement can happen), crossings and extrema refined
//!   by the same root finders ([`crate::response::margins::margins_on_grid`]);
//! - the same Nyquist walk as `analyze`; the growing-pole search only for an unstable loop;
//! - Doppler pulling by Parseval on the shipped day as `analyze` computes it
//!   ([`crate::response::pulling_from_series_detrended`]), but with the day's periodogram
//!   computed once ([`PullingSpectrum`]) and its high bins summed in narrow log bands, so a
//!   design costs about 1500 evaluations of `G/(1+L)` instead of one per FFT bin.
//!
//! A design that `analyze` scans ([`System::needs_scan`]: two arms, a sensor, a long arm) gets
//! the same null-aware scan as `analyze` ([`crate::response::scan`]: every crossing, the exact
//! Nyquist verdict), seconds per design rather than milliseconds; its pulling and growing
//! pole are not computed (the shipped GRACE day does not apply, and no Pade approximant
//! holds 10^5 nulls).

use crate::design::Design;
use crate::link::DopplerSeries;
use crate::requirements::{Requirements, Verdict};
use crate::response::grid::logspace;
use crate::response::margins::{grid_values, margins_on_values};
use crate::response::nyquist::nyquist_on_values;
use crate::response::{db, growing_poles, Loop, MarginSettings};
use crate::system::System;
use crate::verdict::{judge, Analysed, GridMeasures};
use crate::Result;
use num_complex::Complex64;
use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};

/// What [`Metrics`] are computed with.
#[derive(Debug, Clone)]
pub struct MetricSettings {
    /// Band (Hz) of the minimum suppression (`--band 1:10`).
    pub band: (f64, f64),
    /// Points per decade of the base grid (40 by default).
    pub points_per_decade: usize,
    /// The pulling spectrum, or `None` to skip the pulling.
    pub pulling: Option<std::sync::Arc<PullingSpectrum>>,
}

impl MetricSettings {
    /// The default band (1-10 Hz) and grid, with the shipped day's pulling spectrum.
    pub fn with_shipped_day() -> Result<MetricSettings> {
        let day = crate::link::doppler::shipped_day_ref()?;
        Ok(MetricSettings {
            pulling: Some(std::sync::Arc::new(PullingSpectrum::new(day))),
            ..MetricSettings::without_pulling()
        })
    }

    /// The default band and grid, no pulling.
    pub fn without_pulling() -> MetricSettings {
        MetricSettings {
            band: (1.0, 10.0),
            points_per_decade: 40,
            pulling: None,
        }
    }
}

/// How a point of a study ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Stable (Nyquist), every metric computed.
    Ok,
    /// Unstable (Nyquist): the margins are those of an unstable loop; see the e-folding time.
    Unstable,
    /// The Nyquist verdict was refused (e.g. open-loop right-half-plane poles).
    Undecided,
    /// The design did not validate (the message says why).
    Invalid,
    /// A time-domain run diverged.
    Diverged,
    /// A computation failed.
    Failed,
}

impl Status {
    /// The name in CSV/JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Unstable => "unstable",
            Status::Undecided => "undecided",
            Status::Invalid => "invalid",
            Status::Diverged => "diverged",
            Status::Failed => "failed",
        }
    }
}

/// The figures of merit of one design (a flat record: one CSV row). `None`: not defined
/// (no crossing, not computed, or the point failed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// How the point ended.
    pub status: Status,
    /// Why, for a point that is not `ok` (empty otherwise).
    pub message: String,
    /// The Nyquist verdict (`None` if refused or not computed).
    pub stable: Option<bool>,
    /// Lowest unity-gain frequency (Hz).
    pub lower_ugf_hz: Option<f64>,
    /// Phase margin there (deg).
    pub lower_pm_deg: Option<f64>,
    /// Highest unity-gain frequency (Hz).
    pub upper_ugf_hz: Option<f64>,
    /// Smallest phase margin over all crossings (deg).
    pub min_pm_deg: Option<f64>,
    /// Where (Hz).
    pub min_pm_hz: Option<f64>,
    /// Number of unity-gain crossings.
    pub crossings: Option<usize>,
    /// Arm nulls below the upper UGF.
    pub nulls_bridged: Option<usize>,
    /// Smallest suppression `20 log10 |1 + L|` in the band (dB; > 0 suppresses).
    pub min_suppression_db: Option<f64>,
    /// Where (Hz).
    pub min_suppression_hz: Option<f64>,
    /// Largest noise enhancement `max 20 log10 |1/(1+L)|` (dB).
    pub max_enhancement_db: Option<f64>,
    /// Where (Hz).
    pub max_enhancement_hz: Option<f64>,
    /// Doppler pulling (Hz RMS) on the shipped day, Parseval, ends-line removed.
    pub pulling_hz: Option<f64>,
    /// e-folding time (s) of the fastest growing closed-loop pole of an unstable loop.
    pub efold_s: Option<f64>,
    /// Its oscillation frequency (Hz).
    pub growing_pole_hz: Option<f64>,
}

impl Metrics {
    /// A point with no metrics: `status` and why.
    pub fn failed(status: Status, message: impl Into<String>) -> Metrics {
        Metrics {
            status,
            message: message.into(),
            stable: None,
            lower_ugf_hz: None,
            lower_pm_deg: None,
            upper_ugf_hz: None,
            min_pm_deg: None,
            min_pm_hz: None,
            crossings: None,
            nulls_bridged: None,
            min_suppression_db: None,
            min_suppression_hz: None,
            max_enhancement_db: None,
            max_enhancement_hz: None,
            pulling_hz: None,
            efold_s: None,
            growing_pole_hz: None,
        }
    }

    /// The numeric columns, in CSV order (names as [`Metrics::NAMES`]).
    pub fn values(&self) -> [Option<f64>; 15] {
        let u = |x: Option<usize>| x.map(|v| v as f64);
        let b = |x: Option<bool>| x.map(|v| if v { 1.0 } else { 0.0 });
        [
            b(self.stable),
            self.lower_ugf_hz,
            self.lower_pm_deg,
            self.upper_ugf_hz,
            self.min_pm_deg,
            self.min_pm_hz,
            u(self.crossings),
            u(self.nulls_bridged),
            self.min_suppression_db,
            self.min_suppression_hz,
            self.max_enhancement_db,
            self.max_enhancement_hz,
            self.pulling_hz,
            self.efold_s,
            self.growing_pole_hz,
        ]
    }

    /// From [`Metrics::values`] (status `ok`, no message: the caller sets them).
    pub fn from_values(v: &[Option<f64>; 15]) -> Metrics {
        let u = |x: Option<f64>| x.map(|v| v as usize);
        Metrics {
            stable: v[0].map(|x| x != 0.0),
            lower_ugf_hz: v[1],
            lower_pm_deg: v[2],
            upper_ugf_hz: v[3],
            min_pm_deg: v[4],
            min_pm_hz: v[5],
            crossings: u(v[6]),
            nulls_bridged: u(v[7]),
            min_suppression_db: v[8],
            min_suppression_hz: v[9],
            max_enhancement_db: v[10],
            max_enhancement_hz: v[11],
            pulling_hz: v[12],
            efold_s: v[13],
            growing_pole_hz: v[14],
            ..Metrics::failed(Status::Ok, "")
        }
    }

    /// Names of [`Metrics::values`].
    pub const NAMES: [&'static str; 15] = [
        "stable",
        "lower_ugf_hz",
        "lower_pm_deg",
        "upper_ugf_hz",
        "min_pm_deg",
        "min_pm_hz",
        "crossings",
        "nulls_bridged",
        "min_suppression_db",
        "min_suppression_hz",
        "max_enhancement_db",
        "max_enhancement_hz",
        "pulling_hz",
        "efold_s",
        "growing_pole_hz",
    ];
}

/// The metrics of a design (an invalid system is a row with status `invalid`).
pub fn design_metrics(d: &Design, s: &MetricSettings) -> Metrics {
    match System::from_design(d) {
        Ok(sys) => metrics(&sys, s),
        Err(e) => Metrics::failed(Status::Invalid, e.to_string()),
    }
}

/// The metrics of a system's delayed loop (for a two-arm or long-arm design, of its scanned
/// loop: [`scan_metrics`]).
pub fn metrics(sys: &System, s: &MetricSettings) -> Metrics {
    metrics_judged(sys, s, &Requirements::default()).0
}

/// [`metrics`] and `req` judged on the same analysis by the one judge
/// ([`crate::verdict::judge`]; `Err` if it refused a requirement). A point that failed
/// before anything was measured (an invalid system) gives no verdicts.
pub fn metrics_judged(
    sys: &System,
    s: &MetricSettings,
    req: &Requirements,
) -> (Metrics, Result<Vec<Verdict>>) {
    if sys.needs_scan() {
        return scan_metrics_judged(sys, s, req);
    }
    let lp = sys.delayed_loop();
    let (grid, nulls) = metric_grid(&lp, s.points_per_decade);
    let ms = MarginSettings {
        band: s.band,
        slope_at: Vec::new(),
        ..MarginSettings::default()
    };
    // The grid's values of L serve both the margins and the Nyquist walk below.
    let ls = grid_values(&lp, &grid);
    let m = margins_on_values(&lp, &ms, &grid, &nulls, &ls);
    let mut out = Metrics::failed(Status::Ok, "");
    out.lower_ugf_hz = m.lower_ugf.map(|c| c.f);
    out.lower_pm_deg = m.lower_ugf.map(|c| c.phase_margin_deg);
    out.upper_ugf_hz = m.upper_ugf.map(|c| c.f);
    out.min_pm_deg = m.min_phase_margin.map(|c| c.phase_margin_deg);
    out.min_pm_hz = m.min_phase_margin.map(|c| c.f);
    out.crossings = Some(m.crossings.len());
    out.nulls_bridged = Some(m.nulls_bridged);
    out.max_enhancement_db = Some(m.peak_noise_enhancement.db);
    out.max_enhancement_hz = Some(m.peak_noise_enhancement.f);
    let (fs, sdb) = min_suppression(|f| lp.open_loop(f), s.band);
    out.min_suppression_db = Some(sdb);
    out.min_suppression_hz = Some(fs);
    out.pulling_hz = s.pulling.as_ref().map(|p| p.pulling(&lp));
    let nyquist = nyquist_on_values(&lp, &grid, &ls);
    match &nyquist {
        Ok(v) => {
            out.stable = Some(v.stable);
            if !v.stable {
                out.status = Status::Unstable;
                out.message = format!("Nyquist: {} encirclements of -1", v.encirclements);
                let poles = growing_poles(&lp, crate::response::analysis::PADE_ORDER);
                if let Some(p) = poles.poles.first() {
                    out.efold_s = Some(p.efold_s);
                    out.growing_pole_hz = Some(p.f_hz);
                }
            }
        }
        Err(e) => {
            out.status = Status::Undecided;
            out.message = e.to_string();
        }
    }
    let refused = nyquist.as_ref().err().map(|e| e.to_string());
    let verdicts = judge_if_any(sys, req, || {
        Analysed::Grid(GridMeasures {
            margins: &m,
            nyquist: match (&nyquist, &refused) {
                (Ok(v), _) => Ok(v.stable),
                (Err(_), Some(e)) => Err(e.as_str()),
                (Err(_), None) => Err("Nyquist refused"),
            },
            pulling_hz: out.pulling_hz,
            doppler_asd: None,
        })
    });
    (out, verdicts)
}

/// The judge on `a()`, or no verdicts without requirements (nothing is built then).
fn judge_if_any<'a>(
    sys: &System,
    req: &Requirements,
    a: impl FnOnce() -> Analysed<'a>,
) -> Result<Vec<Verdict>> {
    if req.is_empty() {
        Ok(Vec::new())
    } else {
        judge(sys, req, a())
    }
}

/// The metrics of a design `analyze` scans: the loop `G P_k exp(-s tau_loop)` of its arms and
/// sensor walked by [`crate::response::scan::scan`] with `analyze`'s settings, so a sweep row
/// carries `analyze`'s crossings, margins, amplification and verdict. `nulls_bridged`,
/// `pulling_hz` and the growing pole are left empty (see the module documentation).
pub fn scan_metrics(sys: &System, s: &MetricSettings) -> Metrics {
    scan_metrics_judged(sys, s, &Requirements::default()).0
}

fn scan_metrics_judged(
    sys: &System,
    s: &MetricSettings,
    req: &Requirements,
) -> (Metrics, Result<Vec<Verdict>>) {
    use crate::response::scan::{scan, ScanSettings};
    let band = s.band;
    let lp = match sys.two_arm_loop() {
        Ok(lp) => lp,
        Err(e) => {
            return (
                Metrics::failed(Status::Invalid, e.to_string()),
                Ok(Vec::new()),
            )
        }
    };
    let r = match scan(&lp, &ScanSettings::default(), &|_, _| {}) {
        Ok(r) => r,
        Err(e) => {
            return (
                Metrics::failed(Status::Undecided, e.to_string()),
                Ok(Vec::new()),
            )
        }
    };
    let mut out = Metrics::failed(Status::Ok, "");
    out.stable = Some(r.stable);
    out.lower_ugf_hz = r.lower_ugf.map(|c| c.f);
    out.lower_pm_deg = r.lower_ugf.map(|c| c.phase_margin_deg);
    out.upper_ugf_hz = r.upper_ugf.map(|c| c.f);
    out.min_pm_deg = r.worst.first().map(|c| c.phase_margin_deg);
    out.min_pm_hz = r.worst.first().map(|c| c.f);
    out.crossings = usize::try_from(r.crossings).ok();
    out.max_enhancement_db = Some(db(r.max_amplification));
    out.max_enhancement_hz = Some(r.max_amplification_f);
    let (fs, sdb) = min_suppression(|f| lp.open_loop(f), band);
    out.min_suppression_db = Some(sdb);
    out.min_suppression_hz = Some(fs);
    if !r.stable {
        out.status = Status::Unstable;
        out.message = format!("Nyquist: {} encirclements of -1", r.encirclements);
    }
    let verdicts = judge_if_any(sys, req, || Analysed::Scan(&r));
    (out, verdicts)
}

/// The sweep grid: log-spaced from 1e-5 to 1e5 Hz, plus points around every arm null below
/// the last frequency where `2 |G| >= 0.5` (times 1.5), with relative offsets from 1e-6
/// (4 per decade), and those nulls. Above that frequency `|L| < 0.5`: no crossing, and at
/// most 6 dB of enhancement, which the base grid samples; near a null `L` goes to 0 and
/// `1 + L` to 1, so nothing else is to be found there. The innermost offset keeps
/// `|L| ~ |G| 2 pi n 1e-6 < 1` for `|G| < 1e3`, so a null's pair of crossings is bracketed.
pub fn metric_grid(lp: &Loop, per_decade: usize) -> (Vec<f64>, Vec<f64>) {
    let (f_min, f_max) = (1e-5, 1e5);
    let mut f = logspace(f_min, f_max, per_decade.max(4));
    let cut = f
        .iter()
        .rev()
        .find(|&&x| 2.0 * lp.controller.eval_hz(x).norm() >= 0.5)
        .copied()
        .unwrap_or(f_min)
        * 1.5;
    let nulls: Vec<f64> = lp.nulls(cut.min(f_max));
    for (i, &fnull) in nulls.iter().enumerate() {
        let r_max = 0.5 / (i + 1) as f64;
        if r_max <= 1e-6 {
            continue;
        }
        for r in logspace(1e-6, r_max, 4) {
            for x in [fnull * (1.0 - r), fnull * (1.0 + r)] {
                if x >= f_min && x <= f_max {
                    f.push(x);
                }
            }
        }
    }
    f.sort_by(f64::total_cmp);
    f.dedup_by(|b, a| (*b - *a).abs() <= 1e-13 * a.abs());
    (f, nulls)
}

/// The smallest `|1 + L|` in `band` (Hz): 60 points per decade, then a golden-section
/// search in `ln f` around the smallest. Returns `(f, dB)`.
fn min_suppression(open_loop: impl Fn(f64) -> Complex64, band: (f64, f64)) -> (f64, f64) {
    let h = |u: f64| (1.0 + open_loop(u.exp())).norm();
    let mut pts = logspace(band.0, band.1, 60);
    // logspace's ends go through exp(ln x): pin them to the band's edges.
    pts[0] = band.0;
    if let Some(l) = pts.last_mut() {
        *l = band.1;
    }
    let (mut best, mut bv) = (0, f64::INFINITY);
    for (i, &f) in pts.iter().enumerate() {
        let v = h(f.ln());
        if v < bv {
            (best, bv) = (i, v);
        }
    }
    let a = pts[best.saturating_sub(1)].ln();
    let b = pts[(best + 1).min(pts.len() - 1)].ln();
    let (u, v) = golden_min(h, a, b);
    if v < bv {
        (u.exp().clamp(band.0, band.1), db(v))
    } else {
        (pts[best], db(bv))
    }
}

/// Golden-section minimum of `h` on `[a, b]` to 1e-10 in the argument.
fn golden_min(h: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut hc, mut hd) = (h(c), h(d));
    while (b - a).abs() > 1e-10 {
        if hc < hd {
            b = d;
            d = c;
            hd = hc;
            c = b - g * (b - a);
            hc = h(c);
        } else {
            a = c;
            c = d;
            hc = hd;
            d = a + g * (b - a);
            hd = h(d);
        }
    }
    let u = 0.5 * (a + b);
    (u, h(u))
}

/// A Doppler day's periodogram prepared once for many pulling estimates: the round-trip
/// Doppler (twice one-way), its ends-line and mean removed, its real FFT's power per bin
/// (Parseval weights included); the first [`PullingSpectrum::EXACT_BINS`] bins kept one by
/// one, the rest summed in log bands of relative width [`PullingSpectrum::BAND_RATIO`],
/// each at its power-weighted mean frequency.
#[derive(Debug, Clone)]
pub struct PullingSpectrum {
    /// Bin or band frequencies (Hz).
    pub f: Vec<f64>,
    /// Power of each (Hz^2, sums to the variance).
    pub power: Vec<f64>,
    /// Where the day came from.
    pub source: String,
}

impl PullingSpectrum {
    /// Bins below this index are kept one by one.
    pub const EXACT_BINS: usize = 256;
    /// Ratio of a band's upper to lower edge above them.
    pub const BAND_RATIO: f64 = 1.01;

    /// The spectrum of `day` (see the type's doc).
    pub fn new(day: &DopplerSeries) -> PullingSpectrum {
        let x = &day.one_way_hz;
        let n = x.len();
        let mut f = Vec::new();
        let mut power = Vec::new();
        if n < 2 || day.dt.is_nan() || day.dt <= 0.0 {
            return PullingSpectrum {
                f,
                power,
                source: day.source.clone(),
            };
        }
        // As pulling_from_series_detrended on 2 x one-way: the line through the ends, then
        // the mean.
        let (a, b) = (2.0 * x[0], 2.0 * x[n - 1]);
        let mut y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| 2.0 * v - (a + (b - a) * i as f64 / (n - 1) as f64))
            .collect();
        let mean = y.iter().sum::<f64>() / n as f64;
        y.iter_mut().for_each(|v| *v -= mean);
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let mut spec = fft.make_output_vec();
        if fft.process(&mut y, &mut spec).is_err() {
            return PullingSpectrum {
                f,
                power,
                source: day.source.clone(),
            };
        }
        let df = 1.0 / (n as f64 * day.dt);
        let nn = (n as f64) * (n as f64);
        let mut band: Option<(f64, f64, f64)> = None; // (upper edge, sum p, sum p f)
        for (k, c) in spec.iter().enumerate().skip(1) {
            let w = if n.is_multiple_of(2) && k == n / 2 {
                1.0
            } else {
                2.0
            };
            let p = w * c.norm_sqr() / nn;
            let fk = k as f64 * df;
            if k < Self::EXACT_BINS {
                f.push(fk);
                power.push(p);
                continue;
            }
            match &mut band {
                Some((edge, sp, spf)) if fk < *edge => {
                    *sp += p;
                    *spf += p * fk;
                }
                _ => {
                    if let Some((_, sp, spf)) = band.take() {
                        if sp > 0.0 {
                            f.push(spf / sp);
                            power.push(sp);
                        }
                    }
                    band = Some((fk * Self::BAND_RATIO, p, p * fk));
                }
            }
        }
        if let Some((_, sp, spf)) = band {
            if sp > 0.0 {
                f.push(spf / sp);
                power.push(sp);
            }
        }
        PullingSpectrum {
            f,
            power,
            source: day.source.clone(),
        }
    }

    /// The pulling (Hz RMS) of `lp`: `sqrt(sum |G/(1+L)|^2 power)`.
    pub fn pulling(&self, lp: &Loop) -> f64 {
        self.f
            .iter()
            .zip(&self.power)
            .map(|(&f, &p)| lp.controller_closed(f).norm_sqr() * p)
            .sum::<f64>()
            .sqrt()
    }
}
