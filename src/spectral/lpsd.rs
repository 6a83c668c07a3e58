//! LPSD: spectral density on a logarithmic frequency axis with a frequency-dependent
//! segment length (Troebs & Heinzel 2006, Measurement 39, 120-129), planned as LTPDA's
//! `ao/lpsd` (`ltf_plan`) and the public `lpsd` package do.
//!
//! Each frequency `f_j` gets its own segment length `L_j` and (non-integer) bin number
//! `m_j = f_j L_j / fs`; its one DFT bin is evaluated per segment as a dot product with
//! precomputed `window * twiddle` coefficients (no FFT), detrending applied algebraically.
//! Frequencies run in parallel (rayon); results do not depend on the thread count.

use rayon::prelude::*;

use super::window::phasors;
use super::{
    check_series, effective_averages, Detrend, Method, Scaling, Spectrum, Window, WindowSums,
};
use crate::{Error, Result};

/// LPSD settings, named as in LTPDA's `ao/lpsd`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LpsdConfig {
    /// Desired number of frequencies `Jdes` (default 1000).
    pub jdes: usize,
    /// Desired number of averages `Kdes` (default 100): below the frequency where this is
    /// no longer possible the resolution is traded for averages.
    pub kdes: usize,
    /// Smallest bin number used, `bmin` (default 1): the first frequency is `bmin fs / N`.
    pub bmin: f64,
    /// Minimum segment length `Lmin` in samples (default 0).
    pub lmin: usize,
    /// Overlap fraction; `None`: the window's recommended overlap (Hann 50%).
    pub overlap: Option<f64>,
    /// Window (default Hann, periodic).
    pub window: Window,
    /// Per-segment detrending (default mean, as LTPDA's `order = 0`).
    pub detrend: Detrend,
    /// Density (default) or power spectrum.
    pub scaling: Scaling,
}

impl Default for LpsdConfig {
    fn default() -> Self {
        LpsdConfig {
            jdes: 1000,
            kdes: 100,
            bmin: 1.0,
            lmin: 0,
            overlap: None,
            window: Window::Hann,
            detrend: Detrend::Mean,
            scaling: Scaling::Density,
        }
    }
}

impl LpsdConfig {
    /// The overlap fraction in use.
    pub fn overlap_fraction(&self) -> f64 {
        self.overlap
            .unwrap_or_else(|| self.window.recommended_overlap())
    }
}

/// The most LPSD frequencies (`Jdes`) accepted: each one is a pass over the series, so the
/// cost is about `Jdes * N`.
pub const MAX_JDES: usize = 100_000;

/// One planned LPSD frequency.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LpsdBin {
    /// Frequency, Hz.
    pub f: f64,
    /// Resolution `fs / L`, Hz.
    pub r: f64,
    /// Bin number `f / r` (not an integer in general).
    pub m: f64,
    /// Segment length, samples.
    pub l: usize,
    /// Planned number of segments.
    pub k: usize,
}

/// Rounds half up, as LTPDA and the `lpsd` package do (values here are positive).
fn round_half_up(v: f64) -> f64 {
    (v + 0.5).floor()
}

/// The LPSD frequency plan for `n` samples at `fs` Hz (LTPDA's `ltf_plan`).
pub fn lpsd_plan(n: usize, fs: f64, cfg: &LpsdConfig) -> Vec<LpsdBin> {
    let nd = n as f64;
    let xov = 1.0 - cfg.overlap_fraction();
    let bmin = cfg.bmin;
    let fmin = fs / nd * bmin;
    let fmax = fs / 2.0;
    let fresmin = fs / nd;
    let freslim = fresmin * (1.0 + xov * (cfg.kdes.max(1) as f64 - 1.0));
    let logfact = (nd / 2.0).powf(1.0 / cfg.jdes.max(1) as f64) - 1.0;
    let mut out = Vec::new();
    let mut fi = fmin;
    while fi < fmax {
        let mut fres = fi * logfact;
        if fres <= freslim {
            fres = (fres * freslim).sqrt();
        }
        fres = fres.max(fresmin);
        let mut fbin = fi / fres;
        if fbin < bmin {
            fbin = bmin;
            fres = fi / fbin;
        }
        let mut dftlen = round_half_up(fs / fres).min(nd).max(cfg.lmin as f64);
        let nseg = round_half_up((nd - dftlen) / (xov * dftlen) + 1.0);
        if nseg == 1.0 {
            dftlen = nd;
        }
        let l = dftlen as usize;
        let fres = fs / dftlen;
        out.push(LpsdBin {
            f: fi,
            r: fres,
            m: fi / fres,
            l,
            k: nseg.max(1.0) as usize,
        });
        fi += fres;
    }
    out
}

/// Segment starts for length `l` in `n` samples at overlap `olap` (as LTPDA's C core).
fn segment_starts(n: usize, l: usize, olap: f64) -> (usize, f64) {
    let davg = (n - l) as f64 / (1.0 - olap) / l as f64 + 1.0;
    let navg = (round_half_up(davg) as usize).max(1);
    let shift = if navg == 1 {
        1.0
    } else {
        ((n - l) as f64 / (navg - 1) as f64).max(1.0)
    };
    (navg, shift)
}

/// Per-thread buffers, reused across frequencies.
#[derive(Default)]
struct Scratch {
    w: Vec<f64>,
    cr: Vec<f64>,
    ci: Vec<f64>,
}

/// Sums `(x.cr, x.ci, sum x)` over one segment, eight lanes wide so that the compiler
/// vectorises it; the summation order is fixed, so every build gives the same bits.
#[inline(always)]
fn dot3(x: &[f64], cr: &[f64], ci: &[f64]) -> (f64, f64, f64) {
    const W: usize = 8;
    let mut ar = [0.0; W];
    let mut ai = [0.0; W];
    let mut ax = [0.0; W];
    let n = x.len() / W * W;
    let (xh, xt) = x.split_at(n);
    let (rh, rt) = cr.split_at(n);
    let (ih, it) = ci.split_at(n);
    for ((xc, rc), ic) in xh
        .chunks_exact(W)
        .zip(rh.chunks_exact(W))
        .zip(ih.chunks_exact(W))
    {
        for k in 0..W {
            ar[k] += xc[k] * rc[k];
            ai[k] += xc[k] * ic[k];
            ax[k] += xc[k];
        }
    }
    for k in 0..xt.len() {
        ar[k] += xt[k] * rt[k];
        ai[k] += xt[k] * it[k];
        ax[k] += xt[k];
    }
    (reduce8(ar), reduce8(ai), reduce8(ax))
}

/// AVX2 version of [`dot3`]: the same lanes (two 4-wide registers = the eight lanes),
/// the same order of operations and no FMA, hence bit-identical results.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn dot3_avx2(x: &[f64], cr: &[f64], ci: &[f64]) -> (f64, f64, f64) {
    use std::arch::x86_64::*;
    const W: usize = 8;
    let n = x.len().min(cr.len()).min(ci.len());
    let nb = n / W * W;
    let (xp, rp, ip) = (x.as_ptr(), cr.as_ptr(), ci.as_ptr());
    let mut ar0 = _mm256_setzero_pd();
    let mut ar1 = _mm256_setzero_pd();
    let mut ai0 = _mm256_setzero_pd();
    let mut ai1 = _mm256_setzero_pd();
    let mut ax0 = _mm256_setzero_pd();
    let mut ax1 = _mm256_setzero_pd();
    let mut k = 0;
    while k < nb {
        // SAFETY: k + 8 <= nb <= len of all three slices.
        let x0 = _mm256_loadu_pd(xp.add(k));
        let x1 = _mm256_loadu_pd(xp.add(k + 4));
        ar0 = _mm256_add_pd(ar0, _mm256_mul_pd(x0, _mm256_loadu_pd(rp.add(k))));
        ar1 = _mm256_add_pd(ar1, _mm256_mul_pd(x1, _mm256_loadu_pd(rp.add(k + 4))));
        ai0 = _mm256_add_pd(ai0, _mm256_mul_pd(x0, _mm256_loadu_pd(ip.add(k))));
        ai1 = _mm256_add_pd(ai1, _mm256_mul_pd(x1, _mm256_loadu_pd(ip.add(k + 4))));
        ax0 = _mm256_add_pd(ax0, x0);
        ax1 = _mm256_add_pd(ax1, x1);
        k += W;
    }
    let mut ar = [0.0; W];
    let mut ai = [0.0; W];
    let mut ax = [0.0; W];
    _mm256_storeu_pd(ar.as_mut_ptr(), ar0);
    _mm256_storeu_pd(ar.as_mut_ptr().add(4), ar1);
    _mm256_storeu_pd(ai.as_mut_ptr(), ai0);
    _mm256_storeu_pd(ai.as_mut_ptr().add(4), ai1);
    _mm256_storeu_pd(ax.as_mut_ptr(), ax0);
    _mm256_storeu_pd(ax.as_mut_ptr().add(4), ax1);
    for j in 0..n - nb {
        ar[j] += x[nb + j] * cr[nb + j];
        ai[j] += x[nb + j] * ci[nb + j];
        ax[j] += x[nb + j];
    }
    (reduce8(ar), reduce8(ai), reduce8(ax))
}

/// Fixed-order sum of eight lanes.
#[inline(always)]
fn reduce8(a: [f64; 8]) -> f64 {
    ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
}

fn dot3_dispatch(avx2: bool, x: &[f64], cr: &[f64], ci: &[f64]) -> (f64, f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: only called when the CPU reports AVX2.
        return unsafe { dot3_avx2(x, cr, ci) };
    }
    let _ = avx2;
    dot3(x, cr, ci)
}

/// Result at one frequency: mean |X|^2, number of segments, window sums, shift.
struct BinResult {
    p: f64,
    navg: usize,
    sums: WindowSums,
    keff: f64,
}

fn one_bin(
    x: &[f64],
    bin: &LpsdBin,
    cfg: &LpsdConfig,
    offset: f64,
    olap: f64,
    avx2: bool,
    sc: &mut Scratch,
) -> BinResult {
    let l = bin.l;
    let n = x.len();
    sc.w.resize(l, 0.0);
    sc.cr.resize(l, 0.0);
    sc.ci.resize(l, 0.0);
    cfg.window.fill_fast(&mut sc.w, &mut sc.ci);
    let sums = WindowSums::of(&sc.w);
    phasors(
        -2.0 * std::f64::consts::PI * bin.m / l as f64,
        &mut sc.cr,
        &mut sc.ci,
    );
    for ((r, i), w) in sc.cr.iter_mut().zip(sc.ci.iter_mut()).zip(&sc.w) {
        *r *= w;
        *i *= w;
    }
    // Detrending commutes with the DFT: X(x - a - b t) = X(x) - a C(1) - b C(t).
    let c1r: f64 = sc.cr.iter().sum();
    let c1i: f64 = sc.ci.iter().sum();
    let tc = (l as f64 - 1.0) / 2.0;
    let (mut ctr, mut cti, mut stt) = (0.0, 0.0, 0.0);
    if cfg.detrend == Detrend::Linear {
        for (k, (r, i)) in sc.cr.iter().zip(&sc.ci).enumerate() {
            let t = k as f64 - tc;
            ctr += t * r;
            cti += t * i;
            stt += t * t;
        }
    }
    let (navg, shift) = segment_starts(n, l, olap);
    let mut acc = 0.0;
    let mut start = 0.0;
    let lf = l as f64;
    for _ in 0..navg {
        let s0 = (round_half_up(start) as usize).min(n - l);
        start += shift;
        let seg = &x[s0..s0 + l];
        let (mut xr, mut xi, sx) = dot3_dispatch(avx2, seg, &sc.cr, &sc.ci);
        match cfg.detrend {
            Detrend::None => {
                // Undo the global mean removed up front.
                xr += offset * c1r;
                xi += offset * c1i;
            }
            Detrend::Mean => {
                let a = sx / lf;
                xr -= a * c1r;
                xi -= a * c1i;
            }
            Detrend::Linear => {
                let a = sx / lf;
                let stx: f64 = seg
                    .iter()
                    .enumerate()
                    .map(|(k, v)| (k as f64 - tc) * v)
                    .sum();
                let b = if stt > 0.0 { stx / stt } else { 0.0 };
                xr -= a * c1r + b * ctr;
                xi -= a * c1i + b * cti;
            }
        }
        acc += xr * xr + xi * xi;
    }
    let keff = effective_averages(&sc.w, round_half_up(shift) as usize, navg);
    BinResult {
        p: acc / navg as f64,
        navg,
        sums,
        keff,
    }
}

/// LPSD estimate of the one-sided PSD (or power spectrum) of `x` sampled at `fs` Hz.
///
/// Frequencies from [`lpsd_plan`]; at each, `averages` is the number of segments used and
/// `eff_averages` the equivalent independent averages (for the error band
/// [`Spectrum::asd_band`]). Normalisation as Welch/scipy: PSD `2 <|X|^2> / (fs S2)`,
/// power spectrum `2 <|X|^2> / S1^2`.
///
/// ```
/// use armlock::spectral::{lpsd, LpsdConfig};
/// let x: Vec<f64> = (0..20000).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
/// let s = lpsd(&x, 1.0, &LpsdConfig { jdes: 100, ..Default::default() }).unwrap();
/// assert!(s.f.windows(2).all(|w| w[1] > w[0]));
/// ```
pub fn lpsd(x: &[f64], fs: f64, cfg: &LpsdConfig) -> Result<Spectrum> {
    check_series(x, fs)?;
    let olap = cfg.overlap_fraction();
    if !(0.0..1.0).contains(&olap) {
        return Err(Error::input(
            "overlap",
            format!("{olap}: expected a fraction 0 <= overlap < 1"),
        ));
    }
    if cfg.jdes > MAX_JDES {
        return Err(Error::input(
            "lpsd",
            format!(
                "Jdes {}: at most {MAX_JDES} frequencies are supported (each costs a pass over \
                 the series)",
                cfg.jdes
            ),
        ));
    }
    if cfg.jdes < 2 || cfg.kdes < 1 || !(cfg.bmin.is_finite() && cfg.bmin > 0.0) {
        return Err(Error::input(
            "lpsd",
            format!(
                "Jdes {} / Kdes {} / bmin {}: expected Jdes >= 2, Kdes >= 1, bmin > 0",
                cfg.jdes, cfg.kdes, cfg.bmin
            ),
        ));
    }
    let min_len = cfg.lmin.max(16);
    if x.len() < min_len {
        return Err(Error::input(
            "series",
            format!(
                "{} samples are fewer than one segment of {min_len} samples",
                x.len()
            ),
        ));
    }
    // Remove the global mean first so that large offsets do not cost precision in the
    // per-segment algebraic detrending.
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let xc: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let plan = lpsd_plan(x.len(), fs, cfg);
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    // Largest segments first so that the work-stealing finishes evenly.
    let mut order: Vec<usize> = (0..plan.len()).collect();
    order.sort_by_key(|&j| std::cmp::Reverse(plan[j].l));
    let mut res: Vec<(usize, BinResult)> = order
        .par_iter()
        .map_init(Scratch::default, |sc, &j| {
            (j, one_bin(&xc, &plan[j], cfg, mean, olap, avx2, sc))
        })
        .collect();
    res.sort_by_key(|r| r.0);
    let mut psd = Vec::with_capacity(plan.len());
    let mut enbw_bins = 0.0;
    for (j, r) in &res {
        let scale = match cfg.scaling {
            Scaling::Density => 2.0 / (fs * r.sums.s2),
            Scaling::Spectrum => 2.0 / (r.sums.s1 * r.sums.s1),
        };
        psd.push(r.p * scale);
        if *j == 0 {
            enbw_bins = r.sums.enbw_bins();
        }
    }
    Ok(Spectrum {
        f: plan.iter().map(|b| b.f).collect(),
        psd,
        averages: res.iter().map(|r| r.1.navg).collect(),
        eff_averages: res.iter().map(|r| r.1.keff).collect(),
        resolution_hz: plan.iter().map(|b| b.r).collect(),
        segment_len: plan.iter().map(|b| b.l).collect(),
        enbw_bins,
        sample_rate_hz: fs,
        window: cfg.window,
        detrend: cfg.detrend,
        overlap: olap,
        scaling: cfg.scaling,
        method: Method::Lpsd,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn avx2_kernel_is_bit_identical_to_the_portable_one() {
        let avx2 = {
            #[cfg(target_arch = "x86_64")]
            {
                std::arch::is_x86_feature_detected!("avx2")
            }
            #[cfg(not(target_arch = "x86_64"))]
            {
                false
            }
        };
        for n in [0usize, 1, 7, 8, 9, 63, 1000, 4097] {
            let x: Vec<f64> = (0..n)
                .map(|i| ((i * 7919) % 1013) as f64 * 1.1e-3 - 0.5)
                .collect();
            let r: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).cos()).collect();
            let c: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let a = dot3(&x, &r, &c);
            let b = dot3_dispatch(avx2, &x, &r, &c);
            assert_eq!(
                (a.0.to_bits(), a.1.to_bits(), a.2.to_bits()),
                (b.0.to_bits(), b.1.to_bits(), b.2.to_bits()),
                "n = {n}"
            );
            let naive: f64 = x.iter().zip(&r).map(|(p, q)| p * q).sum();
            assert!((a.0 - naive).abs() <= 1e-12 * (1.0 + naive.abs()) * n as f64);
        }
    }

    #[test]
    fn phasors_stay_exact_over_long_arrays() {
        let n = 1 << 20;
        let theta = 2.0 * std::f64::consts::PI * 1234.567 / n as f64;
        let mut re = vec![0.0; n];
        let mut im = vec![0.0; n];
        phasors(theta, &mut re, &mut im);
        for k in [0, 1, 63, 64, 65, 99_999, n - 1] {
            let arg = theta * k as f64;
            let (s, c) = arg.sin_cos();
            // Both sides carry the rounding of the argument theta k (a few ulp of it);
            // beyond that there is no accumulated drift.
            let tol = 1e-15 + 4.0 * f64::EPSILON * arg;
            assert!((re[k] - c).abs() < tol && (im[k] - s).abs() < tol, "k {k}");
        }
    }
}
