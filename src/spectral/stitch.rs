//! Multi-rate stitching: one spectrum from several runs at different sample rates, each
//! used over its valid band, with the seams stated (the paper's Figure 5 joins a 10 s run
//! at 100 kHz with a 500 s run at 10 Hz).

use super::{chi2_quantile_wh, Spectrum};
use crate::{Error, Result};

/// Which part of each trace is trusted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StitchConfig {
    /// A trace's band starts at this many times its lowest resolved frequency (its first
    /// non-zero frequency; default 4: the lowest bins carry few averages and the
    /// detrending's and the window's bias). Four bins suffice only where the window's
    /// sidelobes there lie below the power near DC: a short run that still holds a large
    /// drift (a lock transient) leaks through Hann's sidelobes (about -67 dB six bins out)
    /// into its lowest ten bins, the spike the report's Figure 5 had at its seam; estimate
    /// such a trace with a deep-floor window (Kaiser, beta 16: -154 dB) or raise this.
    pub low_factor: f64,
    /// A trace's band ends at this fraction of its Nyquist frequency (default 0.8: above,
    /// anti-aliasing and decimation filters shape the spectrum).
    pub high_fraction: f64,
}

impl Default for StitchConfig {
    fn default() -> Self {
        StitchConfig {
            low_factor: 4.0,
            high_fraction: 0.8,
        }
    }
}

/// A frequency band, Hz.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Band {
    /// Lower edge, Hz.
    pub lo_hz: f64,
    /// Upper edge, Hz.
    pub hi_hz: f64,
}

/// Where one trace hands over to the next.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Seam {
    /// Handover frequency, Hz: points below come from `from`, at and above from `to`.
    pub f_hz: f64,
    /// Index of the trace below the seam (in the input order).
    pub from: usize,
    /// Index of the trace above the seam.
    pub to: usize,
}

/// A stitched spectrum: per point its value, its uncertainty and where it came from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Stitched {
    /// Frequencies, Hz, increasing.
    pub f: Vec<f64>,
    /// PSD (or power spectrum, as the inputs), per point.
    pub psd: Vec<f64>,
    /// Segments averaged, per point.
    pub averages: Vec<usize>,
    /// Equivalent independent averages, per point.
    pub eff_averages: Vec<f64>,
    /// Frequency resolution, per point, Hz.
    pub resolution_hz: Vec<f64>,
    /// Segment length, per point, samples.
    pub segment_len: Vec<usize>,
    /// Index of the input trace each point comes from.
    pub source: Vec<usize>,
    /// Valid band of each input trace (input order).
    pub bands: Vec<Band>,
    /// Seams, increasing in frequency.
    pub seams: Vec<Seam>,
}

impl Stitched {
    /// `sqrt(psd)`.
    pub fn asd(&self) -> Vec<f64> {
        self.psd.iter().map(|p| p.sqrt()).collect()
    }

    /// ASD confidence band at `±z` sigma, as [`Spectrum::asd_band`].
    pub fn asd_band(&self, z: f64) -> (Vec<f64>, Vec<f64>) {
        self.psd
            .iter()
            .zip(&self.eff_averages)
            .map(|(p, k)| {
                let nu = 2.0 * k;
                let lo = chi2_quantile_wh(nu, -z);
                let hi = chi2_quantile_wh(nu, z);
                (
                    (nu * p / hi).sqrt(),
                    if lo > 0.0 {
                        (nu * p / lo).sqrt()
                    } else {
                        f64::INFINITY
                    },
                )
            })
            .unzip()
    }
}

/// The valid band of one spectrum under `cfg`.
pub fn valid_band(s: &Spectrum, cfg: &StitchConfig) -> Option<Band> {
    let fmin = s.f.iter().cloned().find(|&f| f > 0.0)?;
    Some(Band {
        lo_hz: cfg.low_factor * fmin,
        hi_hz: cfg.high_fraction * s.sample_rate_hz / 2.0,
    })
}

/// Stitches `spectra` (any order, same scaling) into one over the union of their valid
/// bands. Traces are ordered by the upper edge of their band; where two overlap, the
/// seam is the geometric mean of the overlap. Errors ([`Error::Input`]) if there is no
/// trace, a trace has no valid band, or two bands leave a gap.
///
/// ```
/// use armlock::spectral::{stitch, welch, StitchConfig, WelchConfig};
/// let slow: Vec<f64> = (0..8192).map(|i| ((i * 37) % 17) as f64).collect();
/// let fast: Vec<f64> = (0..8192).map(|i| ((i * 53) % 19) as f64).collect();
/// let cfg = WelchConfig { nperseg: Some(1024), ..Default::default() };
/// let a = welch(&slow, 10.0, &cfg).unwrap();
/// let b = welch(&fast, 1000.0, &cfg).unwrap();
/// let s = stitch(&[b, a], &StitchConfig::default()).unwrap();
/// assert_eq!(s.seams.len(), 1);
/// assert_eq!((s.seams[0].from, s.seams[0].to), (1, 0));
/// ```
pub fn stitch(spectra: &[Spectrum], cfg: &StitchConfig) -> Result<Stitched> {
    if spectra.is_empty() {
        return Err(Error::input("stitch", "no spectra to stitch"));
    }
    let mut bands = Vec::with_capacity(spectra.len());
    for (i, s) in spectra.iter().enumerate() {
        match valid_band(s, cfg) {
            Some(b) if b.hi_hz > b.lo_hz => bands.push(b),
            _ => {
                return Err(Error::input(
                    format!("stitch: trace {i}"),
                    format!(
                        "no valid band: {}x its lowest frequency is above {} of its Nyquist",
                        cfg.low_factor, cfg.high_fraction
                    ),
                ))
            }
        }
    }
    if spectra.iter().any(|s| s.scaling != spectra[0].scaling) {
        return Err(Error::input(
            "stitch",
            "spectra mix densities and power spectra: expected one scaling",
        ));
    }
    let mut order: Vec<usize> = (0..spectra.len()).collect();
    order.sort_by(|&a, &b| bands[a].hi_hz.total_cmp(&bands[b].hi_hz));
    // Drop traces whose band adds nothing above the previous one's upper edge.
    let mut used: Vec<usize> = Vec::new();
    for &i in &order {
        if let Some(&last) = used.last() {
            if bands[i].hi_hz <= bands[last].hi_hz {
                continue;
            }
        }
        used.push(i);
    }
    // Seams.
    let mut seams = Vec::new();
    for w in used.windows(2) {
        let (a, b) = (bands[w[0]], bands[w[1]]);
        if b.lo_hz > a.hi_hz {
            return Err(Error::input(
                "stitch",
                format!(
                    "gap between trace {} (valid to {:.4e} Hz) and trace {} (valid from {:.4e} Hz)",
                    w[0], a.hi_hz, w[1], b.lo_hz
                ),
            ));
        }
        let lo = a.lo_hz.max(b.lo_hz);
        seams.push(Seam {
            f_hz: (lo * a.hi_hz).sqrt(),
            from: w[0],
            to: w[1],
        });
    }
    let mut out = Stitched {
        f: vec![],
        psd: vec![],
        averages: vec![],
        eff_averages: vec![],
        resolution_hz: vec![],
        segment_len: vec![],
        source: vec![],
        bands: bands.clone(),
        seams: seams.clone(),
    };
    for (k, &i) in used.iter().enumerate() {
        let lo = if k == 0 {
            bands[i].lo_hz
        } else {
            seams[k - 1].f_hz
        };
        let hi = if k + 1 < used.len() {
            seams[k].f_hz
        } else {
            bands[i].hi_hz
        };
        let s = &spectra[i];
        for j in 0..s.len() {
            let f = s.f[j];
            let last = k + 1 == used.len();
            if f >= lo && (f < hi || (last && f <= hi)) {
                out.f.push(f);
                out.psd.push(s.psd[j]);
                out.averages.push(s.averages[j]);
                out.eff_averages.push(s.eff_averages[j]);
                out.resolution_hz.push(s.resolution_hz[j]);
                out.segment_len.push(s.segment_len[j]);
                out.source.push(i);
            }
        }
    }
    Ok(out)
}
