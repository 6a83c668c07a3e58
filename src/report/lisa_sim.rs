//! The time-domain section of `armlock reproduce --study lisa-mdal`: a short run of the
//! two-arm model (`src/sim/two_arm.rs`) on the stable design `lisa-mdal-e` (lisa-mdal as read,
//! E = 1, is closed-loop unstable: a slow mode, invisible over 100 s, but a report should not
//! show a run of a loop it calls unstable as a success), its locked laser ASD beside the
//! prediction of the discrete closed loop, and the ratio by band with its statistical
//! expectation (docs/lisa-sim.md, "In the report").
//!
//! Two things make a short run comparable with the stationary prediction:
//! - **the comb average.** The closed loop `1/(1+L)` has a comb of nulls 1/tbar = 0.03 Hz
//!   apart. Writing `1 + L = A - B e^{i theta}` with `A = 1 + G Z_D (a + b)` (the loop
//!   without the returned light) and `B = G Z_D (a e_13 + b e_12)` (`e_1j` the arm's delay
//!   FIR), a band much wider than 1/tbar but much narrower than 1/(2 dtau) = 2 Hz holds
//!   every phase `theta` of the common round trip with everything else fixed, and the
//!   Poisson integral `(1/2 pi) int dtheta / |A - B e^{i theta}|^2 = 1/||A|^2 - |B|^2|` gives
//!   the band-averaged PSD in closed form ([`comb_averaged_psd`]);
//! - **the start-up.** The loop closes at the first sample, so the light returned before a
//!   round trip is the laser's zero history. With `r_13 = G Z_D a / A`, `r_12 = G Z_D b / A`
//!   and `D_1j` the round trips, the laser is `nu = sum_m (r_13 D_13 + r_12 D_12)^m u` (`u`
//!   the laser with no returned light; at `f`, `r_1j D_1j` is `beta_1j = r_1j e_1j`), and the word `D_13^i D_12^j` is zero until `i T_13 + j T_12`: the run's laser is the
//!   truncated sum. Averaged over the comb (the `m`s have phases `e^{i m theta}`, so different
//!   `m` do not interfere) and over the Welch segments (each word weighted by the window
//!   energy after it switches on), [`Startup::factor`] is the expected ratio of the estimate to
//!   the stationary PSD; it tends to 1 as the run lengthens.

use super::lisa::LisaClaim;
use crate::design::Design;
use crate::plot::{Color, Figure, Legend, Panel, Series};
use crate::sim::sink::{Control, Frame, FrameSink, Outcome};
use crate::sim::two_arm::{ch2, TwoArm};
use crate::sim::{Model, SimConfig, Simulation};
use crate::spectral::{welch, Detrend, WelchConfig};
use crate::{Error, Result};
use num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The design run (stable; `lisa-mdal` with E = 1 is not).
pub const DESIGN: &str = "lisa-mdal-e";
/// Simulated time (s) of the report's run.
pub const DURATION_S: f64 = 100.0;
/// Start of the analysed stretch (s): after two round trips of the longer arm (2 x 33.6 s),
/// so the start-up residual is the third-order term (see [`Startup`]).
pub const SKIP_S: f64 = 67.5;
/// Welch segment (s): 1 Hz bins, ~60 averages over the analysed 32.5 s.
pub const SEGMENT_S: f64 = 1.0;
/// The noise seed of the report's run.
pub const SEED: u64 = 1;
/// The bands compared (Hz): 100 one-hertz bins each, from where the loop gain is high to
/// above the last unity-gain crossing.
pub const BANDS: [(f64, f64); 5] = [
    (100.0, 200.0),
    (1000.0, 1100.0),
    (3000.0, 3100.0),
    (10e3, 10.1e3),
    (30e3, 30.1e3),
];
/// A band agrees when `|measured/expected - 1|` is within this many standard deviations.
pub const Z_AGREE: f64 = 4.0;

/// The measured band power against the prediction.
#[derive(Debug, Clone, Serialize)]
pub struct BandRatio {
    /// The band (Hz).
    pub band_hz: [f64; 2],
    /// Welch band power / the stationary prediction's band power.
    pub measured_over_predicted: f64,
    /// The ratio expected from the start-up residual ([`Startup::factor`], band-averaged).
    pub expected_ratio: f64,
    /// The relative standard deviation of the band power ([`band_rel_sigma`]):
    /// `sqrt(1.94 / (n K))` for `n` flat Hann bins of `K` equivalent averages (adjacent Hann
    /// periodogram bins correlate by 4/9, the next by 1/36: `1 + 2 (4/9 + 1/36) = 1.94`).
    pub rel_sigma: f64,
    /// `(measured/expected - 1) / rel_sigma`.
    pub z: f64,
}

/// What the report's run gave.
#[derive(Debug, Clone, Serialize)]
pub struct TimeDomainSummary {
    /// The design run.
    pub design: String,
    /// Model, sample rate (Hz), simulated time, analysed stretch (s), seed.
    pub model: String,
    pub sample_rate_hz: f64,
    pub duration_s: f64,
    pub analysed_from_s: f64,
    pub seed: u64,
    /// `completed`, `diverged at ... s` or `interrupted`.
    pub outcome: String,
    /// Peak `|laser|` over the analysed stretch (Hz).
    pub peak_laser_hz: f64,
    /// Equivalent Welch averages per bin.
    pub welch_averages: f64,
    /// Simulated seconds per wall-clock second (the run alone, this machine).
    pub simulated_s_per_wall_s: f64,
    /// Wall time of the run (s).
    pub run_wall_s: f64,
    /// Per band.
    pub bands: Vec<BandRatio>,
}

/// The discrete loop's pieces at `f`: `(A, beta_13, beta_12, N)` with `N` the PSD of the
/// laser's drive (`predicted_asd^2 |1 + L|^2`: the free-running laser and the shot noise
/// through `G Z_D`), so that the stationary PSD is `N / |A - (beta_13 + beta_12) A|^2`.
fn pieces(t: &TwoArm, f: f64) -> (Complex64, Complex64, Complex64, f64) {
    let (g, [a, b], zd) = t.parts(f);
    let (e13, e12) = (1.0 - t.arm_response(0, f), 1.0 - t.arm_response(1, f));
    let big_a = 1.0 + g * zd * (a + b);
    let l = t.open_loop(f);
    let n = t.predicted_asd(f).powi(2) * (1.0 + l).norm_sqr();
    (big_a, g * zd * a * e13 / big_a, g * zd * b * e12 / big_a, n)
}

/// The stationary PSD of the locked laser (Hz^2/Hz) averaged over the 1/tbar comb around
/// `f` (the Poisson integral, module doc): `N / ||A|^2 - |B|^2|`. Valid where the loop's
/// other parts are constant over 1/tbar (above ~1 Hz).
pub fn comb_averaged_psd(t: &TwoArm, f: f64) -> f64 {
    let (a, b13, b12, n) = pieces(t, f);
    n / (a.norm_sqr() * (1.0 - (b13 + b12).norm_sqr()).abs())
}

/// The relative standard deviation of the sum of Welch bins `p` (`k` equivalent averages
/// each): `sqrt(sum_ij rho_ij^2 p_i p_j / k) / sum_i p_i`, with the Hann periodogram
/// correlations `rho^2 = 1, 4/9, 1/36` at 0, 1, 2 bins apart (the bins' DFT coefficients are
/// `Y_k/2 - (Y_(k-1) + Y_(k+1))/4`), the bins' own values standing for their expectations:
/// `sqrt(1.94 / (n k))` for a flat band, more where the band's power is uneven.
pub fn band_rel_sigma(p: &[f64], k: f64) -> f64 {
    const RHO2: [f64; 3] = [1.0, 4.0 / 9.0, 1.0 / 36.0];
    let mut v = 0.0;
    for i in 0..p.len() {
        for (d, r) in RHO2.iter().enumerate() {
            if d == 0 {
                v += r * p[i] * p[i];
            } else if i + d < p.len() {
                v += 2.0 * r * p[i] * p[i + d];
            }
        }
    }
    (v / k).sqrt() / p.iter().sum::<f64>()
}

/// The fraction of a Hann window's energy at or after the fraction `s` of its length.
fn hann_energy_after(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    // w^2 = (1/4)(3/2 - 2 cos 2 pi x + (1/2) cos 4 pi x), integrated from s to 1 over 3/8.
    (1.5 * (1.0 - s) + (2.0 * PI * s).sin() / PI - (4.0 * PI * s).sin() / (8.0 * PI)) / 1.5
}

/// The start-up of a loop closed at `t = 0` with zero history, seen by a Welch estimate
/// over `[from_s, to_s]` (segments of `seg_s`, half overlapped, as [`welch`] lays them):
/// for each order `m` of the returned light and each word `D_13^i D_12^(m-i)`, the mean over
/// the segments of the window energy after the word switches on at `i T_13 + (m-i) T_12`
/// (module doc). Independent of frequency: made once, then [`Startup::factor`] per `f`.
#[derive(Debug, Clone)]
pub struct Startup {
    /// `w[m][i]`: the window weight of the word with `i` round trips of arm 13.
    w: Vec<Vec<f64>>,
}

impl Startup {
    /// The weights for arms of round trips `round_trip_s = [T_13, T_12]` (s).
    pub fn new(round_trip_s: [f64; 2], from_s: f64, to_s: f64, seg_s: f64) -> Self {
        let nseg = (((to_s - from_s - seg_s) / (seg_s / 2.0)).floor().max(0.0) as usize) + 1;
        let weight = |d: f64| -> f64 {
            (0..nseg)
                .map(|k| hann_energy_after((d - from_s) / seg_s - k as f64 / 2.0))
                .sum::<f64>()
                / nseg as f64
        };
        let [t13, t12] = round_trip_s;
        let mut w = Vec::new();
        // Orders up to the first whose earliest word starts after the stretch.
        while (w.len() as f64) * t13.min(t12) <= to_s {
            let m = w.len();
            w.push(
                (0..=m)
                    .map(|i| weight(i as f64 * t13 + (m - i) as f64 * t12))
                    .collect(),
            );
        }
        Startup { w }
    }

    /// The expected Welch estimate at `f` over the stationary comb-averaged PSD
    /// ([`comb_averaged_psd`]): `(1 - |beta|^2) sum_m sum_(i,i') c_i conj(c_i') W(max(d_i,
    /// d_i'))`, `c_i = C(m, i) beta_13^i beta_12^(m-i)` (module doc).
    pub fn factor(&self, t: &TwoArm, f: f64) -> f64 {
        let (_, b13, b12, _) = pieces(t, f);
        let mut total = 0.0;
        let mut c = Vec::new();
        for (m, wm) in self.w.iter().enumerate() {
            c.clear();
            let mut binom = 1.0;
            for i in 0..=m {
                if i > 0 {
                    binom *= (m - i + 1) as f64 / i as f64;
                }
                c.push(binom * b13.powu(i as u32) * b12.powu((m - i) as u32));
            }
            // A pair is there once the later word is: W(max(d_i, d_j)) = min(W_i, W_j), W
            // falling with the switch-on time.
            for (i, ci) in c.iter().enumerate() {
                for (j, cj) in c.iter().enumerate() {
                    total += (ci * cj.conj()).re * wm[i].min(wm[j]);
                }
            }
        }
        total * (1.0 - (b13 + b12).norm_sqr()).abs()
    }

    /// Over `lo..hi` Hz: the comb-averaged stationary prediction integrated
    /// (`int comb_averaged_psd df`, Hz^2) and the start-up's expected estimate over it
    /// (the PSD-weighted mean of [`Startup::factor`]), on a 0.1 Hz midpoint grid (the
    /// loop's structure is 2 Hz wide, 1/(2 dtau); the comb itself is averaged in closed
    /// form).
    pub fn band_prediction(&self, t: &TwoArm, lo: f64, hi: f64) -> (f64, f64) {
        let n = (((hi - lo) / 0.1).round() as usize).max(1);
        let h = (hi - lo) / n as f64;
        let (mut pred, mut expect) = (0.0, 0.0);
        for j in 0..n {
            let f = lo + (j as f64 + 0.5) * h;
            let p = comb_averaged_psd(t, f) * h;
            pred += p;
            expect += p * self.factor(t, f);
        }
        (pred, expect / pred)
    }
}

/// Keeps the laser after `skip` samples and its peak.
struct Laser {
    x: Vec<f64>,
    skip: u64,
}

impl FrameSink for Laser {
    #[inline]
    fn push(&mut self, f: &Frame) -> Result<()> {
        if self.skip == 0 {
            self.x.push(f[ch2::LASER]);
        } else {
            self.skip -= 1;
        }
        Ok(())
    }
}

/// Runs the section: the run, the figure `fig_time_domain` (its files added to `files`),
/// the summary and the claims rows.
pub fn time_domain(
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(TimeDomainSummary, Vec<LisaClaim>)> {
    let mut cfg = SimConfig::from_design(&Design::load(DESIGN)?, Model::TwoArm, DURATION_S, SEED)?;
    // Closed from the first sample: the history before it is zero, the case
    // `Startup` describes (a free-running stretch first would return as a burst).
    cfg.lock_time_s = 0.0;
    let fs = cfg.sample_rate_hz;
    let arms = cfg
        .two_arm
        .as_ref()
        .map(|s| s.arms)
        .ok_or_else(|| Error::failed(format!("{DESIGN}: not a two-arm design")))?;
    let sim = Simulation::new(&cfg)?;
    let Some(t) = sim.model::<TwoArm>() else {
        return Err(Error::failed(format!(
            "{DESIGN}: not run by the two-arm model"
        )));
    };
    let skip = (SKIP_S * fs).round() as u64;
    let mut sink = Laser {
        x: Vec::with_capacity(cfg.samples().saturating_sub(skip) as usize),
        skip,
    };
    let t0 = Instant::now();
    let outcome = sim.run(SEED, &mut sink, Control::default())?;
    let wall = t0.elapsed().as_secs_f64();
    let outcome_txt = match outcome {
        Outcome::Completed => "completed".to_string(),
        Outcome::Diverged { at_s, value_hz } => {
            format!("DIVERGED at {at_s:.3} s ({value_hz:.3e} Hz)")
        }
        Outcome::Interrupted { at_s } => format!("interrupted at {at_s:.3} s"),
    };
    let x = &sink.x;
    let seg = (SEGMENT_S * fs).round() as usize;
    if x.len() < 2 * seg {
        return Err(Error::failed(format!(
            "time-domain run: {} samples kept ({outcome_txt}), fewer than two segments",
            x.len()
        )));
    }
    let cfg_w = WelchConfig {
        nperseg: Some(seg),
        detrend: Detrend::Linear,
        ..WelchConfig::default()
    };
    let s = welch(x, fs, &cfg_w)?;
    let k = s.eff_averages.get(1).copied().unwrap_or(f64::NAN);
    let rt = [2.0 * arms.tau_13, 2.0 * arms.tau_12];
    let to_s = SKIP_S + x.len() as f64 / fs;
    let startup = Startup::new(rt, SKIP_S, to_s, SEGMENT_S);
    let mut bands = Vec::new();
    for (lo, hi) in BANDS {
        let idx: Vec<usize> = (0..s.f.len())
            .filter(|&i| s.f[i] >= lo && s.f[i] < hi)
            .collect();
        let (Some(&first), Some(&last)) = (idx.first(), idx.last()) else {
            return Err(Error::failed(format!(
                "time-domain run: no Welch bin in {lo}-{hi} Hz"
            )));
        };
        let df = s.resolution_hz[first];
        let est: f64 = idx.iter().map(|&i| s.psd[i]).sum::<f64>() * df;
        let (pred, expected) =
            startup.band_prediction(t, s.f[first] - df / 2.0, s.f[last] + df / 2.0);
        let ratio = est / pred;
        let rel_sigma = band_rel_sigma(&idx.iter().map(|&i| s.psd[i]).collect::<Vec<_>>(), k);
        bands.push(BandRatio {
            band_hz: [lo, hi],
            measured_over_predicted: ratio,
            expected_ratio: expected,
            rel_sigma,
            z: (ratio / expected - 1.0) / rel_sigma,
        });
    }
    let summary = TimeDomainSummary {
        design: DESIGN.into(),
        model: Model::TwoArm.name().into(),
        sample_rate_hz: fs,
        duration_s: DURATION_S,
        analysed_from_s: SKIP_S,
        seed: SEED,
        outcome: outcome_txt,
        peak_laser_hz: x.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        welch_averages: k,
        simulated_s_per_wall_s: DURATION_S / wall,
        run_wall_s: wall,
        bands,
    };
    files.extend(figure(t, &s, &startup)?.save(out, "fig_time_domain")?);
    let claims = claims(&summary);
    Ok((summary, claims))
}

/// The measured ASD (1 Hz bins averaged in log bins) beside the comb-averaged prediction,
/// stationary and with the start-up.
fn figure(t: &TwoArm, s: &crate::spectral::Spectrum, startup: &Startup) -> Result<Figure> {
    let edges = crate::response::grid::logspace(2.0, 0.49 * s.sample_rate_hz, 40);
    let (mut fm, mut am, mut ap, mut au) = (vec![], vec![], vec![], vec![]);
    for e in edges.windows(2) {
        let idx: Vec<usize> = (0..s.f.len())
            .filter(|&i| s.f[i] >= e[0] && s.f[i] < e[1])
            .collect();
        if idx.is_empty() {
            continue;
        }
        let mean = idx.iter().map(|&i| s.psd[i]).sum::<f64>() / idx.len() as f64;
        // The prediction averaged over up to 8 of the bin's frequencies, as the estimate is.
        let step = idx.len().div_ceil(8);
        let pts: Vec<f64> = idx.iter().step_by(step).map(|&i| s.f[i]).collect();
        let p: Vec<f64> = pts.iter().map(|&f| comb_averaged_psd(t, f)).collect();
        let pu: f64 = pts
            .iter()
            .zip(&p)
            .map(|(&f, p)| p * startup.factor(t, f))
            .sum::<f64>()
            / pts.len() as f64;
        fm.push((e[0] * e[1]).sqrt());
        am.push(mean.sqrt());
        ap.push((p.iter().sum::<f64>() / p.len() as f64).sqrt());
        au.push(pu.sqrt());
    }
    let panel = Panel::loglog("Frequency [Hz]", "Laser frequency ASD [Hz/√Hz]")
        .series(Series::line("locked laser (two-arm run)", &fm, &am).color(Color::BLUE))
        .series(
            Series::line("discrete closed loop, stationary", &fm, &ap)
                .color(Color::BLACK)
                .dashed(),
        )
        .series(
            Series::line("with the start-up residual", &fm, &au)
                .color(Color::VERMILLION)
                .dashed(),
        )
        .legend(Legend::BottomLeft);
    Ok(Figure::new(format!(
        "{DESIGN}: two-arm run, laser over {SKIP_S}-{DURATION_S} s against the discrete loop"
    ))
    .panel(panel))
}

/// The claims rows of the section.
fn claims(s: &TimeDomainSummary) -> Vec<LisaClaim> {
    let ok = s.outcome == "completed";
    let bands = s
        .bands
        .iter()
        .map(|b| {
            format!(
                "{:.0}-{:.0} Hz: {:.3} (expected {:.3} +- {:.3})",
                b.band_hz[0],
                b.band_hz[1],
                b.measured_over_predicted,
                b.expected_ratio,
                b.rel_sigma * b.expected_ratio
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let agree = s.bands.iter().all(|b| b.z.abs() <= Z_AGREE);
    vec![
        LisaClaim::new(
            "time-domain run (two-arm model, 100 kHz)",
            "Fig. 27-type time series: the loop locks and stays locked",
            format!(
                "{}: {} over {} s, peak |laser| {:.3e} Hz after {} s; {:.1} simulated s per wall s",
                s.design,
                s.outcome,
                s.duration_s,
                s.peak_laser_hz,
                s.analysed_from_s,
                s.simulated_s_per_wall_s
            ),
            if ok { "agrees" } else { "differs" },
            "lisa-mdal (E = 1) is closed-loop unstable (a mode growing e-fold in ~2 days, \
             invisible over 100 s), so the run is of lisa-mdal-e; the model and the rate are \
             docs/lisa-sim.md's",
        ),
        LisaClaim::new(
            "locked laser ASD / discrete closed loop, by band",
            "the time domain follows the frequency-domain prediction",
            bands,
            if agree { "agrees" } else { "differs" },
            &format!(
                "Welch, 1 s Hann segments, K = {:.1} averages per bin, 100 bins per band: \
                 relative scatter sqrt(1.94/(100 K)) for a flat band, more for an uneven one \
                 (the +- column); agrees when every band is within {Z_AGREE} \
                 sigma of the expectation, i.e. the stationary prediction (comb-averaged) times \
                 the start-up residual of the zero history (fig_time_domain, docs/lisa-sim.md)",
                s.welch_averages
            ),
        ),
    ]
}
