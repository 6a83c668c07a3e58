//! Interpolating cubic splines (not-a-knot and natural) on irregular knots; the Doppler
//! chain's step 3 (docs/model.md section 5) uses the not-a-knot one.

use crate::{Error, Result};

/// An interpolating cubic spline through `(x_i, y_i)` (x strictly increasing, any spacing):
/// [`CubicSpline::not_a_knot`] (what the Doppler chain uses) or [`CubicSpline::natural`].
#[derive(Debug, Clone)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl CubicSpline {
    fn check(x: &[f64], y: &[f64]) -> Result<()> {
        if x.len() < 2 || y.len() != x.len() {
            return Err(Error::failed(format!(
                "cubic spline needs at least 2 knots and as many values ({} knots, {} values)",
                x.len(),
                y.len()
            )));
        }
        Ok(())
    }

    /// Builds the not-a-knot spline (MATLAB's `spline`, scipy's default `CubicSpline`): the
    /// third derivative is continuous at the second and the next-to-last knots, so the end
    /// pieces are as accurate as the interior ones (error `O(h^4)` up to the ends, where a
    /// natural spline's forced zero curvature costs `O(h^2)`). Reproduces any cubic exactly.
    /// Needs at least 2 knots (2: the line, 3: the parabola through them).
    ///
    /// ```
    /// use armlock::filter::CubicSpline;
    /// let x: Vec<f64> = (0..6).map(|i| i as f64 * 1.5).collect();
    /// let y: Vec<f64> = x.iter().map(|t| t * t * t - 2.0 * t).collect();
    /// let s = CubicSpline::not_a_knot(&x, &y).unwrap();
    /// assert!((s.eval(0.4) - (0.4f64.powi(3) - 0.8)).abs() < 1e-12);
    /// ```
    pub fn not_a_knot(x: &[f64], y: &[f64]) -> Result<Self> {
        Self::check(x, y)?;
        let n = x.len();
        if n == 2 {
            return Self::natural(x, y);
        }
        if n == 3 {
            // The parabola: constant second derivative, twice the second divided difference.
            let d2 = 2.0 * ((y[2] - y[1]) / (x[2] - x[1]) - (y[1] - y[0]) / (x[1] - x[0]))
                / (x[2] - x[0]);
            return Ok(CubicSpline {
                x: x.to_vec(),
                y: y.to_vec(),
                m: vec![d2; 3],
            });
        }
        // Rows for the interior second derivatives M_1..M_{n-2}:
        // a M_{i-1} + b M_i + c M_{i+1} = r, with the end conditions
        // M_0 = (1 + p) M_1 - p M_2 (p = h_0/h_1) and
        // M_{n-1} = (1 + q) M_{n-2} - q M_{n-3} (q = h_{n-2}/h_{n-3}) substituted.
        let k = n - 2;
        let h = |i: usize| x[i + 1] - x[i];
        let mut rows = interior_rows(x, y);
        let p = h(0) / h(1);
        let q = h(n - 2) / h(n - 3);
        {
            let [a, b, c, _] = &mut rows[0];
            *b += *a * (1.0 + p);
            *c -= *a * p;
            *a = 0.0;
        }
        {
            let [a, b, c, _] = &mut rows[k - 1];
            *b += *c * (1.0 + q);
            *a -= *c * q;
            *c = 0.0;
        }
        let mi = thomas(&rows);
        let mut m = vec![0.0; n];
        m[1..n - 1].copy_from_slice(&mi);
        m[0] = (1.0 + p) * m[1] - p * m[2];
        m[n - 1] = (1.0 + q) * m[n - 2] - q * m[n - 3];
        Ok(CubicSpline {
            x: x.to_vec(),
            y: y.to_vec(),
            m,
        })
    }

    /// Builds the natural spline (zero second derivative at the ends). Needs at least 2 knots.
    pub fn natural(x: &[f64], y: &[f64]) -> Result<Self> {
        Self::check(x, y)?;
        let n = x.len();
        let mut m = vec![0.0; n];
        if n > 2 {
            m[1..n - 1].copy_from_slice(&thomas(&interior_rows(x, y)));
        }
        Ok(CubicSpline {
            x: x.to_vec(),
            y: y.to_vec(),
            m,
        })
    }

    #[inline]
    fn eval_in(&self, i: usize, t: f64) -> f64 {
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        let h = x1 - x0;
        let a = (x1 - t) / h;
        let b = (t - x0) / h;
        a * self.y[i]
            + b * self.y[i + 1]
            + ((a * a * a - a) * self.m[i] + (b * b * b - b) * self.m[i + 1]) * h * h / 6.0
    }

    /// Value at `t` (clamped to the end polynomials outside the knots).
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.x.len();
        let i = match self.x.partition_point(|&x| x <= t) {
            0 => 0,
            p => (p - 1).min(n - 2),
        };
        self.eval_in(i, t)
    }

    /// Values on the uniform grid `start + k * dt`, `k < len` (one pass over the knots).
    pub fn eval_grid(&self, start: f64, dt: f64, len: usize) -> Vec<f64> {
        let n = self.x.len();
        let mut out = Vec::with_capacity(len);
        let mut i = 0;
        for k in 0..len {
            let t = start + k as f64 * dt;
            while i + 2 < n && self.x[i + 1] <= t {
                i += 1;
            }
            out.push(self.eval_in(i, t));
        }
        out
    }
}

/// The spline's equations for the interior second derivatives `M_1..M_{n-2}`:
/// `h0/6 M_{i-1} + (h0 + h1)/3 M_i + h1/6 M_{i+1}` = the change of slope at knot `i`, as rows
/// `[a, b, c, r]`.
fn interior_rows(x: &[f64], y: &[f64]) -> Vec<[f64; 4]> {
    (1..x.len() - 1)
        .map(|i| {
            let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
            let r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
            [h0 / 6.0, (h0 + h1) / 3.0, h1 / 6.0, r]
        })
        .collect()
}

/// Solves a tridiagonal system given as rows `[a, b, c, r]` (`a` of the first row and `c` of
/// the last are ignored) by the Thomas algorithm.
fn thomas(rows: &[[f64; 4]]) -> Vec<f64> {
    let k = rows.len();
    let mut c = vec![0.0; k];
    let mut d = vec![0.0; k];
    for (j, &[a, b, cc, r]) in rows.iter().enumerate() {
        if j == 0 {
            c[j] = cc / b;
            d[j] = r / b;
        } else {
            let den = b - a * c[j - 1];
            c[j] = cc / den;
            d[j] = (r - a * d[j - 1]) / den;
        }
    }
    let mut m = vec![0.0; k];
    for j in (0..k).rev() {
        let next = if j + 1 < k { m[j + 1] } else { 0.0 };
        m[j] = d[j] - c[j] * next;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spline_reproduces_cubics_inside() {
        // A natural spline reproduces a straight line exactly.
        let x: Vec<f64> = (0..10).map(|i| i as f64 * 1.5).collect();
        let y: Vec<f64> = x.iter().map(|v| 3.0 - 2.0 * v).collect();
        let s = CubicSpline::natural(&x, &y).unwrap();
        for t in [0.0, 0.3, 7.7, 13.5] {
            assert!((s.eval(t) - (3.0 - 2.0 * t)).abs() < 1e-12);
        }
        let g = s.eval_grid(0.25, 0.5, 20);
        for (k, v) in g.iter().enumerate() {
            let t = 0.25 + 0.5 * k as f64;
            assert!((v - (3.0 - 2.0 * t)).abs() < 1e-12);
        }
    }

    #[test]
    fn not_a_knot_matches_scipy_and_reproduces_cubics() {
        // scipy's CubicSpline (not-a-knot) through 25 irregular knots, 301 points between and
        // beyond them (fixtures/doppler/make_spline.py).
        let text = include_str!("../../fixtures/doppler/spline_not_a_knot.csv");
        let (mut x, mut y, mut t, mut want) = (vec![], vec![], vec![], vec![]);
        for line in text.lines().skip(2) {
            let f: Vec<&str> = line.split(',').collect();
            let (a, b): (f64, f64) = (f[1].parse().unwrap(), f[2].parse().unwrap());
            if f[0] == "knot" {
                x.push(a);
                y.push(b);
            } else {
                t.push(a);
                want.push(b);
            }
        }
        assert_eq!((x.len(), t.len()), (25, 301));
        let s = CubicSpline::not_a_knot(&x, &y).unwrap();
        let mut worst = 0.0f64;
        for (ti, wi) in t.iter().zip(&want) {
            let v = s.eval(*ti);
            worst = worst.max((v - wi).abs());
            assert!((v - wi).abs() < 1e-10 * 1e3, "{ti}: {v} vs {wi}");
        }
        println!("not-a-knot vs scipy: worst {worst:.2e} (values up to 1e3)");
        // Any cubic exactly, on irregular knots; the natural spline cannot (its ends have zero
        // curvature), which shows the check can fail.
        let cubic = |v: f64| 0.3 * v * v * v - 2.0 * v * v + v - 4.0;
        let yc: Vec<f64> = x.iter().map(|&v| cubic(v)).collect();
        let nak = CubicSpline::not_a_knot(&x, &yc).unwrap();
        let nat = CubicSpline::natural(&x, &yc).unwrap();
        let scale = yc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (mut e_nak, mut e_nat) = (0.0f64, 0.0f64);
        for &ti in &t {
            e_nak = e_nak.max((nak.eval(ti) - cubic(ti)).abs());
            e_nat = e_nat.max((nat.eval(ti) - cubic(ti)).abs());
        }
        assert!(e_nak < 1e-11 * scale, "not-a-knot: {e_nak}");
        assert!(e_nat > 1e-3 * scale, "natural: {e_nat}");
        // Three knots: the parabola; two: the line.
        let p = CubicSpline::not_a_knot(&[0.0, 1.0, 3.0], &[1.0, 2.0, 10.0]).unwrap();
        assert!((p.eval(2.0) - 5.0).abs() < 1e-12); // y = 1 + x^2
        let l = CubicSpline::not_a_knot(&[0.0, 2.0], &[1.0, 5.0]).unwrap();
        assert!((l.eval(0.5) - 2.0).abs() < 1e-12);
    }

    /// The orbital Doppler (1.6 MHz one way, 5600 s period) sampled every 10 s and splined to
    /// 10 Hz: over the first 100 s the not-a-knot error stays within the textbook cubic-spline
    /// bound `5/384 h^4 max|f''''|` (3.3e-4 Hz here; measured 2.9e-4 Hz, deterministic), which
    /// the natural spline's forced zero curvature exceeds by four orders (3.9 Hz).
    #[test]
    fn not_a_knot_has_no_end_error() {
        let (a, w, h) = (1.6e6, 2.0 * std::f64::consts::PI / 5600.0, 10.0);
        let f = |t: f64| a * (w * t + 0.4).sin();
        let x: Vec<f64> = (0..200).map(|i| i as f64 * h).collect();
        let y: Vec<f64> = x.iter().map(|&t| f(t)).collect();
        let bound = 5.0 / 384.0 * h.powi(4) * a * w.powi(4);
        let end_err = |s: &CubicSpline| {
            (0..1000)
                .map(|k| {
                    let t = k as f64 * 0.1;
                    (s.eval(t) - f(t)).abs()
                })
                .fold(0.0f64, f64::max)
        };
        let nak = end_err(&CubicSpline::not_a_knot(&x, &y).unwrap());
        let nat = end_err(&CubicSpline::natural(&x, &y).unwrap());
        println!("first 100 s: not-a-knot {nak:.3e} Hz, natural {nat:.3e} Hz, bound {bound:.3e}");
        assert!(nak < bound, "{nak} vs {bound}");
        assert!(nat > 1e3 * bound, "{nat}");
    }
}
