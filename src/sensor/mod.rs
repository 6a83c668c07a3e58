//! Two-arm sensors (LISA.md section 2): a sensor is a signal-mapping vector
//! `S_k = [a_k(f), b_k(f)]` on `[phi_13, phi_12]`, and its response is
//! `P_k = a_k P_13 + b_k P_12` with the exact arms `P_1j = 1 - exp(-s 2 tau_1j)`.
//!
//! - [`Arms`]: the two one-way light times, validated; `tbar = tau_12 + tau_13`,
//!   `dtau = tau_12 - tau_13`;
//! - [`Sensor`]: what a sensor provides (its mapping, a bound on it for the Nyquist tail);
//! - [`Single`], [`Common`], [`Difference`] ([`basic`]), [`Dual`], [`Mdal`] ([`dual`]);
//! - [`AnySensor`]: the registry, static dispatch (no `dyn` in the hot loops). Adding a
//!   sensor is a new file with a type implementing [`Sensor`] and one line in
//!   [`registry!`](AnySensor)'s invocation below;
//! - [`TwoArmLoop`]: the open loop `L = G P_k exp(-s tau_loop)`.
//!
//! ```
//! use armlock::sensor::{Arms, Common, Sensor};
//! use num_complex::Complex64;
//! let arms = Arms::new(16.55, 16.805).unwrap(); // one-way times of arms 13 and 12 (s)
//! let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * 1e-4);
//! let p = Common.response(&arms, s);
//! assert!((p.norm() - 2.0 * (s * arms.tbar()).norm()).abs() < 1e-3 * p.norm());
//! ```

pub mod basic;
pub mod dual;
pub mod fast;

pub use basic::{Common, Difference, Single};
pub use dual::{crossover_fc, crossover_fd, Dual, Mdal};
pub use fast::FastLti;

use crate::lti::Lti;
use crate::{Error, Result};
use num_complex::Complex64;
use std::f64::consts::PI;

/// The longest one-way arm time accepted (s): 1000 s is 3e11 m, far beyond any mission;
/// a longer value is almost certainly a unit error.
pub const MAX_ARM_TIME_S: f64 = 1e3;

/// The two arms seen from the master: one-way light times (s) of arm 13 and arm 12.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arms {
    /// One-way time of arm 13 (s), the first mapping component.
    pub tau_13: f64,
    /// One-way time of arm 12 (s), the second mapping component.
    pub tau_12: f64,
}

impl Arms {
    /// Validated arms; errors name `arms[0].tau_s` (arm 13) or `arms[1].tau_s` (arm 12).
    pub fn new(tau_13: f64, tau_12: f64) -> Result<Arms> {
        Arms::with_keys(tau_13, tau_12, "arms[0].tau_s", "arms[1].tau_s")
    }

    /// As [`Arms::new`] with the keys the errors name.
    pub fn with_keys(tau_13: f64, tau_12: f64, key_13: &str, key_12: &str) -> Result<Arms> {
        check_arm_time(tau_13, key_13)?;
        check_arm_time(tau_12, key_12)?;
        Ok(Arms { tau_13, tau_12 })
    }

    /// Arms from the mean round trip `tbar` and the half-difference `dtau` (s).
    pub fn from_tbar_dtau(tbar: f64, dtau: f64) -> Result<Arms> {
        Arms::new((tbar - dtau) / 2.0, (tbar + dtau) / 2.0)
    }

    /// `tbar = tau_12 + tau_13`, the mean round trip (s).
    pub fn tbar(&self) -> f64 {
        self.tau_12 + self.tau_13
    }

    /// `dtau = tau_12 - tau_13`, half the difference of the round trips (s).
    pub fn dtau(&self) -> f64 {
        self.tau_12 - self.tau_13
    }

    /// `[P_13(s), P_12(s)]`, each `1 - exp(-s 2 tau_1j)`, exact.
    #[inline]
    pub fn responses(&self, s: Complex64) -> [Complex64; 2] {
        let one = Complex64::new(1.0, 0.0);
        [
            one - (-s * (2.0 * self.tau_13)).exp(),
            one - (-s * (2.0 * self.tau_12)).exp(),
        ]
    }

    /// The longer round trip (s): the fastest-turning delay in a sensor's response.
    pub fn max_round_trip(&self) -> f64 {
        2.0 * self.tau_13.max(self.tau_12)
    }
}

fn check_arm_time(t: f64, key: &str) -> Result<()> {
    if !t.is_finite() || t <= 0.0 {
        return Err(Error::input(
            key,
            format!("one-way arm time must be finite and > 0 s, got {t}"),
        ));
    }
    if t > MAX_ARM_TIME_S {
        return Err(Error::input(
            key,
            format!(
                "one-way arm time {t} s is above the limit of {MAX_ARM_TIME_S} s (a unit error?)"
            ),
        ));
    }
    Ok(())
}

/// A two-arm sensor: a signal-mapping vector on `[phi_13, phi_12]`.
pub trait Sensor {
    /// Short name (`single`, `common`, ...).
    fn name(&self) -> &'static str;

    /// `[a_k(s), b_k(s)]` at the Laplace variable `s` (rad/s).
    fn mapping(&self, s: Complex64) -> [Complex64; 2];

    /// A bound on `|a_k(i w')| + |b_k(i w')|` valid for every `w' >= w` (rad/s), non-increasing
    /// in `w`, or `None` if none can be given at `w` (used by the Nyquist tail).
    fn mapping_bound(&self, w: f64) -> Option<f64>;

    /// The sensor's filters (for pole checks: any right-half-plane pole makes the open loop
    /// unstable by itself).
    fn filters(&self) -> Vec<&Lti> {
        vec![]
    }

    /// `P_k(s) = a_k P_13 + b_k P_12`.
    #[inline]
    fn response(&self, arms: &Arms, s: Complex64) -> Complex64 {
        let [a, b] = self.mapping(s);
        let [p13, p12] = arms.responses(s);
        a * p13 + b * p12
    }
}

/// Generates [`AnySensor`]: one variant per registered sensor type, dispatched by `match`.
macro_rules! registry {
    ($($variant:ident => $name:literal),* $(,)?) => {
        /// Any registered sensor (static dispatch by `match`).
        // Made once per loop; boxing the large variant would add an indirection per sample.
        #[allow(clippy::large_enum_variant)]
        #[derive(Debug, Clone, PartialEq)]
        pub enum AnySensor {
            $(
                #[doc = concat!("The `", $name, "` sensor.")]
                $variant($variant),
            )*
        }

        /// The registered sensors' names.
        pub const SENSOR_NAMES: &[&str] = &[$($name),*];

        impl Sensor for AnySensor {
            fn name(&self) -> &'static str {
                match self { $(AnySensor::$variant(x) => x.name(),)* }
            }
            #[inline]
            fn mapping(&self, s: Complex64) -> [Complex64; 2] {
                match self { $(AnySensor::$variant(x) => x.mapping(s),)* }
            }
            fn mapping_bound(&self, w: f64) -> Option<f64> {
                match self { $(AnySensor::$variant(x) => x.mapping_bound(w),)* }
            }
            fn filters(&self) -> Vec<&Lti> {
                match self { $(AnySensor::$variant(x) => x.filters(),)* }
            }
        }

        $(impl From<$variant> for AnySensor {
            fn from(x: $variant) -> Self { AnySensor::$variant(x) }
        })*
    };
}

registry! {
    Single => "single",
    Common => "common",
    Difference => "difference",
    Dual => "dual",
    Mdal => "modified-dual",
}

impl AnySensor {
    /// The sensor `name` on `arms` with the default filters (`E = 1`, Table 5's crossover
    /// filters for `arms.tbar()`). `key` names the sensor's key in errors (e.g. `sensor.type`).
    pub fn by_name(name: &str, arms: &Arms, key: &str) -> Result<AnySensor> {
        Ok(match name {
            "single" => Single.into(),
            "common" => Common.into(),
            "difference" => Difference.into(),
            "dual" => Dual::new(arms, None, "sensor.e")?.into(),
            "modified-dual" | "mdal" => Mdal::new(arms, None, None, None, "sensor")?.into(),
            _ => {
                return Err(Error::input(
                    key,
                    format!(
                        "unknown sensor {name:?}; expected one of {}",
                        SENSOR_NAMES.join(", ")
                    ),
                ))
            }
        })
    }
}

/// Relative degree (poles minus zeros) of a system: a product adds, a sum takes its
/// branches' minimum. Proper means `>= 0`.
pub fn relative_degree(h: &Lti) -> i64 {
    match h {
        Lti::Zpk { zeros, poles, .. } => poles.len() as i64 - zeros.len() as i64,
        Lti::Product(v) => v.iter().map(relative_degree).sum(),
        Lti::Sum(v) => v.iter().map(relative_degree).min().unwrap_or(0),
    }
}

/// Checks that `h` is proper (numerator degree <= denominator degree); the error names `key`.
pub fn check_proper(h: &Lti, key: &str) -> Result<()> {
    let d = relative_degree(h);
    if d < 0 {
        return Err(Error::input(
            key,
            format!(
                "filter is improper (numerator degree exceeds the denominator's by {}); expected a proper filter",
                -d
            ),
        ));
    }
    if h.has_rhp_poles() {
        return Err(Error::input(
            key,
            "filter has right-half-plane poles; expected a stable filter",
        ));
    }
    Ok(())
}

/// A bound on `|h(i w')|` for every `w' >= w` (rad/s), non-increasing in `w`: for `w` above
/// every root's magnitude a zpk leaf obeys `|k| prod(w + |z|) / prod(w - |p|)` when it has at
/// least as many poles as zeros; products multiply and sums add. `None` when `w` is not above
/// every root, or a leaf has more zeros than poles (after merging a product's leaves).
pub fn tail_bound(h: &Lti, w: f64) -> Option<f64> {
    fn leaves<'a>(h: &'a Lti, out: &mut Vec<&'a Lti>) {
        match h {
            Lti::Product(v) => v.iter().for_each(|x| leaves(x, out)),
            _ => out.push(h),
        }
    }
    let mut fac = Vec::new();
    leaves(h, &mut fac);
    // Merge the zpk leaves of a product into one (k, zeros, poles) so that a zero in one leaf
    // can be paired with a pole in another; sums stay separate factors.
    let (mut k, mut nz, mut np) = (1.0f64, Vec::new(), Vec::new());
    let mut other = 1.0;
    for f in fac {
        match f {
            Lti::Zpk {
                k: kk,
                zeros,
                poles,
            } => {
                k *= kk.abs();
                nz.extend(zeros.iter().map(|z| z.norm()));
                np.extend(poles.iter().map(|p| p.norm()));
            }
            Lti::Sum(v) => {
                let mut s = 0.0;
                for b in v {
                    s += tail_bound(b, w)?;
                }
                other *= s;
            }
            Lti::Product(_) => unreachable!("flattened"),
        }
    }
    if nz.len() > np.len() || np.iter().chain(nz.iter()).any(|&r| r >= w) {
        return None;
    }
    let mut b = k * other;
    for z in &nz {
        b *= w + z;
    }
    for p in &np {
        b /= w - p;
    }
    Some(b)
}

/// The two-arm open loop `L(s) = G(s) P_k(s) exp(-s tau_loop)` (LISA.md section 3).
#[derive(Debug, Clone, PartialEq)]
pub struct TwoArmLoop {
    controller: Lti,
    fast: FastLti,
    sensor: AnySensor,
    arms: Arms,
    loop_delay: f64,
}

/// `exp(-i x)` without a complex `exp` (the argument is on the imaginary axis).
#[inline]
pub(crate) fn cis_neg(x: f64) -> Complex64 {
    let (s, c) = x.sin_cos();
    Complex64::new(c, -s)
}

impl TwoArmLoop {
    /// The loop with controller `G`, sensor, arms and a pure loop delay (s, finite, >= 0;
    /// the error names `loop_delay_s`).
    pub fn new(controller: Lti, sensor: AnySensor, arms: Arms, loop_delay: f64) -> Result<Self> {
        if !loop_delay.is_finite() || loop_delay < 0.0 {
            return Err(Error::input(
                "loop_delay_s",
                format!("must be finite and >= 0 s, got {loop_delay}"),
            ));
        }
        Ok(TwoArmLoop {
            fast: FastLti::new(&controller),
            controller,
            sensor,
            arms,
            loop_delay,
        })
    }

    /// The controller `G`.
    pub fn controller(&self) -> &Lti {
        &self.controller
    }
    /// The sensor.
    pub fn sensor(&self) -> &AnySensor {
        &self.sensor
    }
    /// The arms.
    pub fn arms(&self) -> &Arms {
        &self.arms
    }
    /// The loop delay (s).
    pub fn loop_delay(&self) -> f64 {
        self.loop_delay
    }

    /// Everything at `s` (any complex `s`, rad/s): `(G, P_k, L)`.
    #[inline]
    pub fn parts(&self, s: Complex64) -> (Complex64, Complex64, Complex64) {
        let g = self.fast.eval(s);
        let p = self.sensor.response(&self.arms, s);
        let d = (-s * self.loop_delay).exp();
        (g, p, g * p * d)
    }

    /// On the axis at `f` Hz: `(G, [a, b], P_k, L)`, with the delays as `sin_cos`.
    #[inline]
    pub fn parts_hz(&self, f: f64) -> (Complex64, [Complex64; 2], Complex64, Complex64) {
        let w = 2.0 * PI * f;
        self.parts_hz_with(f, self.delays().map(|d| cis_neg(w * d)))
    }

    /// The delays (s) of the loop's phasors: `[2 tau_13, 2 tau_12, tau_loop]`.
    #[inline]
    pub fn delays(&self) -> [f64; 3] {
        [
            2.0 * self.arms.tau_13,
            2.0 * self.arms.tau_12,
            self.loop_delay,
        ]
    }

    /// [`TwoArmLoop::parts_hz`] given the phasors `exp(-i 2 pi f d)` of [`TwoArmLoop::delays`]
    /// (the scan's walk advances them by rotation instead of three `sin_cos`).
    #[inline]
    pub fn parts_hz_with(
        &self,
        f: f64,
        [e13, e12, el]: [Complex64; 3],
    ) -> (Complex64, [Complex64; 2], Complex64, Complex64) {
        let w = 2.0 * PI * f;
        let s = Complex64::new(0.0, w);
        let g = self.fast.eval(s);
        let [a, b] = self.sensor.mapping(s);
        let one = Complex64::new(1.0, 0.0);
        let p = a * (one - e13) + b * (one - e12);
        (g, [a, b], p, g * p * el)
    }

    /// Open loop at `f` Hz.
    #[inline]
    pub fn open_loop(&self, f: f64) -> Complex64 {
        self.parts_hz(f).3
    }
}
