//! The constant-mapping sensors: single arm, common (sum) and difference.

use super::Sensor;
use num_complex::Complex64;

const ONE: Complex64 = Complex64::new(1.0, 0.0);
const ZERO: Complex64 = Complex64::new(0.0, 0.0);

/// Arm 13 alone: `S = [1, 0]`, `P = P_13`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Single;

/// The common (sum) sensor: `S = [1, 1]`, `P_+ = 2 (1 - cos(2 pi f dtau) e^{-s tbar})`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Common;

/// The difference sensor: `S = [1, -1]`, `P_- = -2i sin(2 pi f dtau) e^{-s tbar}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Difference;

impl Sensor for Single {
    fn name(&self) -> &'static str {
        "single"
    }
    #[inline]
    fn mapping(&self, _s: Complex64) -> [Complex64; 2] {
        [ONE, ZERO]
    }
    fn mapping_bound(&self, _w: f64) -> Option<f64> {
        Some(1.0)
    }
}

impl Sensor for Common {
    fn name(&self) -> &'static str {
        "common"
    }
    #[inline]
    fn mapping(&self, _s: Complex64) -> [Complex64; 2] {
        [ONE, ONE]
    }
    fn mapping_bound(&self, _w: f64) -> Option<f64> {
        Some(2.0)
    }
}

impl Sensor for Difference {
    fn name(&self) -> &'static str {
        "difference"
    }
    #[inline]
    fn mapping(&self, _s: Complex64) -> [Complex64; 2] {
        [ONE, -ONE]
    }
    fn mapping_bound(&self, _w: f64) -> Option<f64> {
        Some(2.0)
    }
}
