//! Power-law (`f^n`) noise: the one spec type ([`PowerLaw`]) the design, the budget and the
//! simulators share, and its generator ([`PowerLawNoise`]).
//!
//! [`PowerLawNoise`] makes noise of one-sided ASD `asd_at_1hz * f^exponent` (exponent
//! -2..=2) by integrating (`y[n] = y[n-1] + w[n]`) or first-differencing
//! (`y[n] = w[n] - w[n-1]`) white Gaussian noise `|exponent|` times. These are exact inverses
//! of each other and have an exact physical meaning: the running sum of independent Gaussian
//! increments *is* a continuous random walk (Wiener process) sampled at `fs`, and a phasemeter
//! that differences white phase samples produces exactly the first difference. The discrete
//! ASD is `asd_at_1hz * f^exponent * (sin(x)/x)^exponent`, `x = pi f / fs`
//! ([`PowerLawNoise::discrete_asd_hz`]): exact at low frequency, within 1% (0.09 dB) of the
//! power law below `0.078 fs` per integration/difference, and off by `(2/pi)^exponent`
//! (3.9 dB per order) at Nyquist. For the random walk that deviation is not an error at all:
//! `pi^2 / sin^2(pi f/fs) = sum_k 1/(f/fs + k)^2` is the continuous `1/f^2` spectrum aliased
//! by sampling.
//!
//! Integrators start at zero (docs/model.md section 4: noise integrators at zero at t = 0), so a
//! random walk starts at 0; differentiators start from a drawn history, so differenced noise is
//! stationary from the first sample.

use super::gauss4::Gauss4;
use super::stream::{gaussian, Xoshiro256PlusPlus};
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// A power-law noise specification: one-sided ASD `asd_at_1hz * (f / 1 Hz)^exponent`
/// (unit/sqrt(Hz), e.g. Hz/sqrt(Hz) for frequency noise). The one spec type the design, the
/// noise budget and the simulators share; [`PowerLaw::at_rate`] makes its generator.
///
/// ```
/// use armlock::noise::PowerLaw;
/// let laser = PowerLaw { asd_at_1hz: 40e3, exponent: -1 };
/// assert_eq!(laser.asd(10.0), 4e3);
/// assert_eq!(laser.at_rate(4e3).unwrap().exponent(), -1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PowerLaw {
    /// ASD at 1 Hz (>= 0).
    pub asd_at_1hz: f64,
    /// Exponent of `f`, one of -2..=2 (integrated or differentiated white noise).
    pub exponent: i32,
}

impl PowerLaw {
    /// The ASD at `f` Hz.
    #[inline]
    pub fn asd(&self, f: f64) -> f64 {
        self.asd_at_1hz * f.powi(self.exponent)
    }

    /// Its generator at sample rate `fs` (an error for an exponent outside -2..=2, a negative
    /// level or a bad rate).
    pub fn at_rate(&self, fs: f64) -> Result<PowerLawNoise> {
        PowerLawNoise::new(self.asd_at_1hz, self.exponent, fs)
    }
}

/// Configuration of a power-law noise source with one-sided ASD `asd_at_1hz * f^exponent`
/// (unit/sqrt(Hz), `f` in Hz) at sample rate `fs`.
///
/// ```
/// use armlock::noise::{stream_rng, PowerLawNoise};
/// // free-running laser frequency noise, 40 kHz/sqrt(Hz) * (1 Hz / f), at 100 kHz
/// let laser = PowerLawNoise::new(40e3, -1, 100e3).unwrap();
/// let mut st = laser.state(stream_rng(1, 0));
/// let x: Vec<f64> = (0..1000).map(|_| laser.sample(&mut st)).collect();
/// assert!(x.iter().all(|v| v.is_finite()));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerLawNoise {
    asd_at_1hz: f64,
    exponent: i32,
    fs: f64,
    /// Standard deviation of the white sequence before integration/differencing.
    sigma: f64,
}

/// The state of a [`PowerLawNoise`]: its generator and integrator/differentiator memory.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerLawNoiseState {
    /// The generator (public so a caller can inspect or reuse it).
    pub rng: Xoshiro256PlusPlus,
    s1: f64,
    s2: f64,
}

/// The state of a [`PowerLawNoise`] drawn in blocks ([`PowerLawNoise::fill_block`]).
#[derive(Debug, Clone)]
pub struct PowerLawBlockState {
    g: Gauss4,
    s1: f64,
    s2: f64,
}

impl PowerLawNoise {
    /// A source of ASD `asd_at_1hz * f^exponent`; `exponent` in -2..=2, `asd_at_1hz >= 0`,
    /// `fs > 0`.
    pub fn new(asd_at_1hz: f64, exponent: i32, fs: f64) -> Result<Self> {
        let origin = "noise";
        if !(asd_at_1hz.is_finite() && asd_at_1hz >= 0.0) {
            return Err(Error::input(
                origin,
                format!("ASD at 1 Hz {asd_at_1hz}: expected a finite value >= 0"),
            ));
        }
        if !(-2..=2).contains(&exponent) {
            return Err(Error::input(
                origin,
                format!("exponent {exponent}: expected an integer in -2..=2"),
            ));
        }
        if !(fs.is_finite() && fs > 0.0) {
            return Err(Error::input(
                origin,
                format!("sample rate {fs} Hz: expected a positive finite number"),
            ));
        }
        // White noise of ASD A has variance A^2 fs / 2. A running sum has gain
        // 1 / (2 sin(pi f/fs)) ~ fs / (2 pi f), so scaling by 2 pi / fs per integration (and
        // fs / (2 pi) per difference) makes the low-frequency ASD exactly A f^exponent.
        let sigma = asd_at_1hz * (fs / 2.0).sqrt() * (2.0 * PI / fs).powi(-exponent);
        Ok(PowerLawNoise {
            asd_at_1hz,
            exponent,
            fs,
            sigma,
        })
    }

    /// A state drawing from `rng` (e.g. [`stream_rng`]`(seed, k)`).
    pub fn state(&self, mut rng: Xoshiro256PlusPlus) -> PowerLawNoiseState {
        let (mut s1, mut s2) = (0.0, 0.0);
        // Differentiators start from a drawn history (stationary output from sample 0).
        if self.exponent >= 1 {
            s1 = self.sigma * gaussian(&mut rng);
        }
        if self.exponent == 2 {
            s2 = self.sigma * gaussian(&mut rng);
        }
        PowerLawNoiseState { rng, s1, s2 }
    }

    /// The next sample (one Gaussian draw).
    #[inline(always)]
    pub fn sample(&self, st: &mut PowerLawNoiseState) -> f64 {
        let mut w = gaussian(&mut st.rng);
        self.shape(&mut st.s1, &mut st.s2, std::slice::from_mut(&mut w));
        w
    }

    /// A state drawing four lanes at a time ([`Gauss4`] seeded from `rng` after the
    /// differentiators' history is drawn from it as [`Self::state`] does): for
    /// [`Self::fill_block`]. Its samples are not [`Self::state`]'s, but have the same law.
    pub fn block_state(&self, rng: Xoshiro256PlusPlus) -> PowerLawBlockState {
        let PowerLawNoiseState { mut rng, s1, s2 } = self.state(rng);
        PowerLawBlockState {
            g: Gauss4::new(&mut rng),
            s1,
            s2,
        }
    }

    /// The next `out.len()` samples of a [`PowerLawBlockState`] (the normals four lanes at a
    /// time, then [`Self::shape`]).
    pub fn fill_block(&self, st: &mut PowerLawBlockState, out: &mut [f64]) {
        st.g.fill(out);
        self.shape(&mut st.s1, &mut st.s2, out);
    }

    /// Turns standard normals `w` in place into samples: `sigma w`, then the running sums
    /// or differences with memory `s1`, `s2` (the one place this arithmetic is written:
    /// [`Self::sample`] passes one normal, [`Self::fill_block`] a block).
    #[inline(always)]
    fn shape(&self, s1: &mut f64, s2: &mut f64, w: &mut [f64]) {
        let sigma = self.sigma;
        match self.exponent {
            -2 => {
                for x in w {
                    *s1 += sigma * *x;
                    *s2 += *s1;
                    *x = *s2;
                }
            }
            -1 => {
                for x in w {
                    *s1 += sigma * *x;
                    *x = *s1;
                }
            }
            1 => {
                for x in w {
                    let v = sigma * *x;
                    *x = v - *s1;
                    *s1 = v;
                }
            }
            2 => {
                for x in w {
                    let v = sigma * *x;
                    *x = v - 2.0 * *s1 + *s2;
                    *s2 = *s1;
                    *s1 = v;
                }
            }
            _ => {
                for x in w {
                    *x *= sigma;
                }
            }
        }
    }

    /// The specified ASD `asd_at_1hz * f^exponent` at `f` Hz.
    pub fn asd_hz(&self, f: f64) -> f64 {
        self.asd_at_1hz * f.powi(self.exponent)
    }

    /// The exact ASD of the generated sequence at `f` Hz (`0 < f <= fs/2`):
    /// `asd_hz(f) * (sin(x)/x)^exponent`, `x = pi f / fs`.
    pub fn discrete_asd_hz(&self, f: f64) -> f64 {
        let x = PI * f / self.fs;
        self.asd_hz(f) * (x.sin() / x).powi(self.exponent)
    }

    /// Standard deviation of the white sequence before integration/differencing.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Sample rate (Hz).
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// The exponent of `f`.
    pub fn exponent(&self) -> i32 {
        self.exponent
    }

    /// The ASD at 1 Hz.
    pub fn asd_at_1hz(&self) -> f64 {
        self.asd_at_1hz
    }
}
