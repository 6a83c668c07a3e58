//! Bilinear mapping of continuous roots to discrete ones, keeping `1 - z` accurate.

use super::Method;
use crate::error::{Error, Result};
use num_complex::Complex64;

/// A discrete root `z`, stored with `eps = 1 - z` computed directly from the continuous root,
/// so roots very close to `z = 1` keep their relative precision.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DRoot {
    pub eps: Complex64,
}

impl DRoot {
    /// The root at `z = -1` (what a zero at infinity maps to).
    pub const MINUS_ONE: DRoot = DRoot {
        eps: Complex64 { re: 2.0, im: 0.0 },
    };

    pub fn z(&self) -> Complex64 {
        Complex64::new(1.0, 0.0) - self.eps
    }

    /// `1 - |z|`, accurate near the unit circle (negative outside it).
    pub fn closeness(&self) -> f64 {
        let z = self.z();
        (2.0 * self.eps.re - self.eps.norm_sqr()) / (1.0 + z.norm())
    }
}

/// A discrete zpk in `z^-1` form: `gain * prod(1 - z_j z^-1) / prod(1 - p_j z^-1)`, with as
/// many zeros as poles; complex roots appear once each (the member with positive imaginary
/// part stands for its conjugate pair).
#[derive(Debug, Clone)]
pub(crate) struct DZpk {
    pub gain: f64,
    pub zeros_real: Vec<DRoot>,
    pub zeros_cplx: Vec<DRoot>,
    pub poles_real: Vec<DRoot>,
    pub poles_cplx: Vec<DRoot>,
}

/// Splits roots into real ones and one representative per conjugate pair; errors on unpaired
/// complex roots or non-finite values.
fn split_roots(
    roots: &[Complex64],
    what: &str,
    origin: &str,
) -> Result<(Vec<Complex64>, Vec<Complex64>)> {
    let mut real = Vec::new();
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    for (i, r) in roots.iter().enumerate() {
        if !r.re.is_finite() || !r.im.is_finite() {
            return Err(Error::input(
                origin,
                format!("{what}[{i}] = {r} is not finite"),
            ));
        }
        if r.im == 0.0 {
            real.push(*r);
        } else if r.im > 0.0 {
            upper.push(*r);
        } else {
            lower.push(*r);
        }
    }
    // Each upper root needs a conjugate partner among the lower ones.
    let mut used = vec![false; lower.len()];
    for u in &upper {
        let tol = 1e-9 * u.norm();
        let hit = lower
            .iter()
            .enumerate()
            .find(|(j, l)| !used[*j] && (l.conj() - u).norm() <= tol);
        match hit {
            Some((j, _)) => used[j] = true,
            None => {
                return Err(Error::input(
                    origin,
                    format!(
                    "{what}: complex root {u} has no conjugate partner (the system must be real)"
                ),
                ))
            }
        }
    }
    if used.iter().any(|u| !u) {
        return Err(Error::input(
            origin,
            format!("{what}: complex roots must come in conjugate pairs"),
        ));
    }
    Ok((real, upper))
}

/// The root at `z = 0` (a pure delay factor `1 - 0 z^-1 = 1`).
const ORIGIN: DRoot = DRoot {
    eps: Complex64 { re: 1.0, im: 0.0 },
};

/// Bilinear transform of a continuous zpk `k prod(s - z)/prod(s - p)` (rad/s) at `fs`.
///
/// Each excess pole contributes a factor `(1 + z^-1)` (a zero at `z = -1`), each excess zero a
/// factor `1/(1 + z^-1)`. A zpk with `m` excess zeros is accepted only when the caller moves
/// `m` factors `(1 + z^-1)` in from other series stages (`excess_zeros_ok >= m`): its own
/// factors `1/(1 + z^-1)` are then dropped (padded with poles at `z = 0`, which in `z^-1` form
/// is just an FIR numerator). `strip` factors `(1 + z^-1)` of its excess poles are removed the
/// same way (moved out to cancel another stage's excess zeros): those zeros go to `z = 0`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn discretise_zpk(
    k: f64,
    zeros: &[Complex64],
    poles: &[Complex64],
    fs: f64,
    method: Method,
    origin: &str,
    excess_zeros_ok: usize,
    strip: usize,
) -> Result<DZpk> {
    if !k.is_finite() {
        return Err(Error::input(origin, format!("gain {k} is not finite")));
    }
    let (nz, np) = (zeros.len(), poles.len());
    if nz > np + excess_zeros_ok {
        return Err(Error::input(
            origin,
            format!(
                "{nz} zeros but only {np} poles{}: the system must be proper (a \
                 differentiator needs poles from other stages in series with it)",
                if excess_zeros_ok > 0 {
                    format!(" and {excess_zeros_ok} excess poles in series")
                } else {
                    String::new()
                }
            ),
        ));
    }
    if strip > np.saturating_sub(nz) {
        return Err(Error::failed(format!(
            "{origin}: internal: cannot move {strip} factors (1 + z^-1) out of a stage with \
             {nz} zeros and {np} poles"
        )));
    }
    let (zr, zc) = split_roots(zeros, "zeros", origin)?;
    let (pr, pc) = split_roots(poles, "poles", origin)?;
    let mut gain = Complex64::new(k, 0.0);
    let mut map = |a: Complex64, is_zero: bool| -> Result<DRoot> {
        let c = method.c_for(a, fs);
        let den = Complex64::new(c, 0.0) - a;
        if den.norm() == 0.0 {
            return Err(Error::input(
                origin,
                format!("root {a} rad/s sits at the bilinear singularity s = {c}: choose another sample rate or method"),
            ));
        }
        if is_zero {
            gain *= den;
        } else {
            gain /= den;
        }
        Ok(DRoot {
            eps: -2.0 * a / den,
        })
    };
    let mut zeros_real = Vec::new();
    let mut zeros_cplx = Vec::new();
    let mut poles_real = Vec::new();
    let mut poles_cplx = Vec::new();
    for a in zr {
        zeros_real.push(map(a, true)?);
    }
    for a in zc {
        let r = map(a, true)?;
        // the conjugate contributes the conjugate factor: |den|^2 overall.
        map(a.conj(), true)?;
        zeros_cplx.push(r);
    }
    for a in pr {
        poles_real.push(map(a, false)?);
    }
    for a in pc {
        let r = map(a, false)?;
        map(a.conj(), false)?;
        poles_cplx.push(r);
    }
    for i in nz..np {
        zeros_real.push(if i - nz < strip {
            ORIGIN
        } else {
            DRoot::MINUS_ONE
        });
    }
    poles_real.extend(std::iter::repeat_n(ORIGIN, nz.saturating_sub(np)));
    Ok(DZpk {
        gain: gain.re,
        zeros_real,
        zeros_cplx,
        poles_real,
        poles_cplx,
    })
}
