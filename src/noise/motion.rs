//! Spacecraft motion as a LISA arm signal sees it: a sensing noise of the two-arm (eq. 34)
//! budget ([`crate::response::lisa::mdal_budget`]). Its levels are the white paper's Table 6
//! ([`crate::response::lisa::MdalNoise`]), not a `[noise]` key (see [`super::clock`]).

use std::f64::consts::PI;

/// The frequency noise (Hz/sqrt(Hz)) of a displacement noise of `cycles` cycles/sqrt(Hz)
/// below `corner_hz`, shaped `sqrt(1 + (f/corner)^4)` above it (the shape as extracted,
/// unverified): `2 pi f` times the phase noise.
///
/// ```
/// let n = armlock::noise::motion::frequency_noise_hz(2.5e-3, 0.3, 0.3);
/// assert!((n - 2.0 * std::f64::consts::PI * 0.3 * 2.5e-3 * 2f64.sqrt()).abs() < 1e-15);
/// ```
pub fn frequency_noise_hz(cycles: f64, corner_hz: f64, f: f64) -> f64 {
    let w = 2.0 * PI * f;
    w * cycles * (1.0 + (f / corner_hz).powi(4)).sqrt()
}
