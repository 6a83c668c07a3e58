//! The dual (Sutton & Shaddock) and modified-dual (MDAL, McKenzie et al.) sensors, and the
//! white paper's Table 5 crossover filters (LISA.md section 2).

use super::{check_proper, tail_bound, Arms, FastLti, Sensor};
use crate::lti::Lti;
use crate::{Error, Result};
use num_complex::Complex64;
use std::f64::consts::PI;

fn re(x: f64) -> Complex64 {
    Complex64::new(x, 0.0)
}

/// `q / (s dtau)`; on the imaginary axis (the scan's every sample) without a complex
/// division: `q / (i y) = (Im q - i Re q) / y`.
#[inline]
fn over_s_dtau(q: Complex64, s: Complex64, dtau: f64) -> Complex64 {
    if s.re == 0.0 {
        let y = s.im * dtau;
        Complex64::new(q.im / y, -q.re / y)
    } else {
        q / (s * dtau)
    }
}

/// Table 5's common-arm crossover `F_C(s) = g_a g_b (s + z_b) / (s (s + p_b))` for the mean
/// round trip `tbar` (s): `g_a = 1/tbar`, `z_b = 2 pi 5/(13 tbar)`, `p_b = 2 pi 5/(2 tbar)`,
/// `g_b = p_b/z_b` (roots in rad/s). Its `1/s` makes `F_C P_+ -> 2` at DC.
pub fn crossover_fc(tbar: f64) -> Lti {
    let zb = 2.0 * PI * 5.0 / (13.0 * tbar);
    let pb = 2.0 * PI * 5.0 / (2.0 * tbar);
    Lti::Zpk {
        k: (1.0 / tbar) * (pb / zb),
        zeros: vec![re(-zb)],
        poles: vec![re(0.0), re(-pb)],
    }
}

/// Table 5's dual-arm crossover `F_D(s) = s^4 / ((s + p_c)(s + p_d)(s + p_e)^2)` for `tbar`
/// (s): `p_c = 7/(5 tbar)`, `p_d = 11/(20 tbar)` (no `2 pi`, as in the table),
/// `p_e = 2 pi/(90 tbar)`.
pub fn crossover_fd(tbar: f64) -> Lti {
    let (pc, pd, pe) = (
        7.0 / (5.0 * tbar),
        11.0 / (20.0 * tbar),
        2.0 * PI / (90.0 * tbar),
    );
    Lti::Zpk {
        k: 1.0,
        zeros: vec![re(0.0); 4],
        poles: vec![re(-pc), re(-pd), re(-pe), re(-pe)],
    }
}

fn check_dtau(arms: &Arms, what: &str) -> Result<f64> {
    let d = arms.dtau();
    if d == 0.0 {
        return Err(Error::input(
            "arms",
            format!(
                "the {what} sensor needs arms of different lengths (dtau = tau_12 - tau_13 = 0)"
            ),
        ));
    }
    Ok(d)
}

/// The dual sensor: `S = [1 - E/(s dtau), 1 + E/(s dtau)]`, `P_D = P_+ - (E/(s dtau)) P_-`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dual {
    e: Lti,
    fe: FastLti,
    dtau: f64,
}

impl Dual {
    /// A dual sensor for `arms`, `E = 1` unless given; `key` names `E` in errors.
    pub fn new(arms: &Arms, e: Option<Lti>, key: &str) -> Result<Dual> {
        let dtau = check_dtau(arms, "dual")?;
        let e = e.unwrap_or_else(|| Lti::gain(1.0));
        check_proper(&e, key)?;
        Ok(Dual {
            fe: FastLti::new(&e),
            e,
            dtau,
        })
    }

    /// The combining filter `E`.
    pub fn e(&self) -> &Lti {
        &self.e
    }
    /// `dtau` (s) of the arms it was made for.
    pub fn dtau(&self) -> f64 {
        self.dtau
    }
}

impl Sensor for Dual {
    fn name(&self) -> &'static str {
        "dual"
    }
    #[inline]
    fn mapping(&self, s: Complex64) -> [Complex64; 2] {
        let q = over_s_dtau(self.fe.eval(s), s, self.dtau);
        [1.0 - q, 1.0 + q]
    }
    fn mapping_bound(&self, w: f64) -> Option<f64> {
        Some(2.0 + 2.0 * tail_bound(&self.e, w)? / (w * self.dtau.abs()))
    }
    fn filters(&self) -> Vec<&Lti> {
        vec![&self.e]
    }
}

/// The modified dual sensor (MDAL): `S = [H_+ - H_-, H_+ + H_-]` with `H_+ = F_C + F_D`,
/// `H_- = (E/(s dtau)) F_D`, so `P_M = P_+ H_+ - P_- H_-`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mdal {
    fc: Lti,
    fd: Lti,
    e: Lti,
    fast: [FastLti; 3],
    dtau: f64,
}

impl Mdal {
    /// An MDAL sensor for `arms`: `E = 1`, `F_C`, `F_D` from Table 5 for `arms.tbar()` unless
    /// given. Errors name `{key}.e`, `{key}.crossover_c`, `{key}.crossover_d`.
    pub fn new(
        arms: &Arms,
        e: Option<Lti>,
        fc: Option<Lti>,
        fd: Option<Lti>,
        key: &str,
    ) -> Result<Mdal> {
        let dtau = check_dtau(arms, "modified-dual")?;
        let e = e.unwrap_or_else(|| Lti::gain(1.0));
        let fc = fc.unwrap_or_else(|| crossover_fc(arms.tbar()));
        let fd = fd.unwrap_or_else(|| crossover_fd(arms.tbar()));
        check_proper(&e, &format!("{key}.e"))?;
        check_proper(&fc, &format!("{key}.crossover_c"))?;
        check_proper(&fd, &format!("{key}.crossover_d"))?;
        Ok(Mdal {
            fast: [FastLti::new(&fc), FastLti::new(&fd), FastLti::new(&e)],
            fc,
            fd,
            e,
            dtau,
        })
    }

    /// Common crossover `F_C`.
    pub fn fc(&self) -> &Lti {
        &self.fc
    }
    /// Dual crossover `F_D`.
    pub fn fd(&self) -> &Lti {
        &self.fd
    }
    /// The dual sensor's `E`.
    pub fn e(&self) -> &Lti {
        &self.e
    }
    /// `dtau` (s).
    pub fn dtau(&self) -> f64 {
        self.dtau
    }

    /// `(H_+, H_-)` at `s`.
    #[inline]
    pub fn h(&self, s: Complex64) -> (Complex64, Complex64) {
        let [fc, fd, e] = &self.fast;
        let fd = fd.eval(s);
        (fc.eval(s) + fd, over_s_dtau(e.eval(s) * fd, s, self.dtau))
    }
}

impl Sensor for Mdal {
    fn name(&self) -> &'static str {
        "modified-dual"
    }
    #[inline]
    fn mapping(&self, s: Complex64) -> [Complex64; 2] {
        let (hp, hm) = self.h(s);
        [hp - hm, hp + hm]
    }
    fn mapping_bound(&self, w: f64) -> Option<f64> {
        let (fc, fd, e) = (
            tail_bound(&self.fc, w)?,
            tail_bound(&self.fd, w)?,
            tail_bound(&self.e, w)?,
        );
        Some(2.0 * (fc + fd) + 2.0 * e * fd / (w * self.dtau.abs()))
    }
    fn filters(&self) -> Vec<&Lti> {
        vec![&self.fc, &self.fd, &self.e]
    }
}
