//! Clock noise as a LISA beat note sees it: a sensing noise of the two-arm (eq. 34) budget
//! ([`crate::response::lisa::mdal_budget`]). Its levels are the white paper's Table 6
//! ([`crate::response::lisa::MdalNoise`]), not a `[noise]` key: the two-arm budget does not
//! read the design's `[noise]` yet, so it is not in the registry.

/// The frequency noise (Hz/sqrt(Hz)) of a beat note at heterodyne frequency `delta_hz` from
/// the clocks of its two spacecraft, each of fractional-frequency ASD `y_at_1hz / sqrt(f)`
/// and independent: `|Delta| sqrt(2) y(f)`.
///
/// ```
/// let n = armlock::noise::clock::beat_noise_hz(-15e6, 2.4e-12, 4.0);
/// assert!((n - 15e6 * 2f64.sqrt() * 1.2e-12).abs() < 1e-12 * n);
/// ```
pub fn beat_noise_hz(delta_hz: f64, y_at_1hz: f64, f: f64) -> f64 {
    let y = y_at_1hz / f.sqrt();
    delta_hz.abs() * 2f64.sqrt() * y
}
