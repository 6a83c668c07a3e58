//! The points of a sweep: `--vary KEY=a:b:n[:log]` axes and their cartesian product.
//!
//! Point `i` of a product of axes with lengths `n_0, n_1, ...` takes value `i mod n_last` of
//! the last axis, the others in row-major order (the first axis varies slowest), so the
//! order of the rows does not depend on how a sweep is sharded.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Most points a sweep may have (the product of the axes' lengths).
pub const MAX_POINTS: usize = 100_000;

/// One varied key: `n` values from `lo` to `hi`, linear or log-spaced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// The design key (as for `--set`).
    pub key: String,
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Number of values (>= 1).
    pub n: usize,
    /// Log-spaced (needs `0 < lo`).
    pub log: bool,
}

impl Axis {
    /// Parses `KEY=a:b:n[:log]` (`lin` may be written for the default).
    pub fn parse(spec: &str) -> Result<Axis> {
        let origin = format!("--vary {spec}");
        let bad = |m: String| Error::input(origin.clone(), m);
        let (key, range) = spec
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=a:b:n[:log], e.g. `stages.G0.k=2:6:9`".into()))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("empty key".into()));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        if !(3..=4).contains(&parts.len()) {
            return Err(bad(format!(
                "expected a:b:n or a:b:n:log after `{key}=`, found `{range}`"
            )));
        }
        let num = |s: &str, what: &str| -> Result<f64> {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("{what} `{s}` is not a finite number")))
        };
        let lo = num(parts[0], "start")?;
        let hi = num(parts[1], "end")?;
        let n: usize = parts[2]
            .parse()
            .map_err(|_| bad(format!("n `{}` is not a whole number >= 1", parts[2])))?;
        if n < 1 {
            return Err(bad("n must be >= 1".into()));
        }
        if lo > hi {
            return Err(bad(format!("start {lo} > end {hi}")));
        }
        if n > 1 && lo == hi {
            return Err(bad(format!("start = end = {lo} with n = {n} > 1")));
        }
        let log = match parts.get(3) {
            None | Some(&"lin") => false,
            Some(&"log") => true,
            Some(other) => return Err(bad(format!("spacing `{other}`: expected `log` or `lin`"))),
        };
        if log && lo <= 0.0 {
            return Err(bad(format!("log spacing needs start > 0, found {lo}")));
        }
        Ok(Axis {
            key: key.to_string(),
            lo,
            hi,
            n,
            log,
        })
    }

    /// Value `i` of `0..n`.
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 {
            return self.lo;
        }
        if i == self.n - 1 {
            return self.hi;
        }
        let t = i as f64 / (self.n - 1) as f64;
        if self.log {
            (self.lo.ln() + t * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + t * (self.hi - self.lo)
        }
    }

    /// Every value.
    pub fn values(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.value(i)).collect()
    }
}

/// The cartesian product of axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// The axes, first varying slowest.
    pub axes: Vec<Axis>,
}

impl Grid {
    /// The product of `axes` (at least one, distinct keys, at most [`MAX_POINTS`] points).
    pub fn new(axes: Vec<Axis>) -> Result<Grid> {
        if axes.is_empty() {
            return Err(Error::input(
                "--vary",
                "a sweep needs at least one `--vary KEY=a:b:n[:log]`",
            ));
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.key == a.key) {
                return Err(Error::input(
                    format!("--vary {}", a.key),
                    "the key is varied twice",
                ));
            }
        }
        let mut total: usize = 1;
        for a in &axes {
            total = total.saturating_mul(a.n);
        }
        if total > MAX_POINTS {
            return Err(Error::input(
                "--vary",
                format!(
                    "{total} points in all ({}); the limit is {MAX_POINTS}: shard bigger \
                     studies into several sweeps",
                    axes.iter()
                        .map(|a| a.n.to_string())
                        .collect::<Vec<_>>()
                        .join(" x ")
                ),
            ));
        }
        Ok(Grid { axes })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.n).product()
    }

    /// Whether there are no points (never, for a grid made by [`Grid::new`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The axis indices of point `i`.
    pub fn indices(&self, mut i: usize) -> Vec<usize> {
        let mut idx = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            idx[k] = i % a.n;
            i /= a.n;
        }
        idx
    }

    /// The values of point `i`, one per axis.
    pub fn point(&self, i: usize) -> Vec<f64> {
        self.indices(i)
            .iter()
            .zip(&self.axes)
            .map(|(&j, a)| a.value(j))
            .collect()
    }

    /// Point `i` as `--set` overrides (values written so they read back exactly).
    pub fn overrides(&self, i: usize) -> Vec<(String, String)> {
        self.axes
            .iter()
            .zip(self.point(i))
            .map(|(a, v)| (a.key.clone(), format_value(v)))
            .collect()
    }
}

/// A float as a TOML value that reads back to the same `f64` (shortest round-trip form,
/// always with a decimal point or exponent so it stays a float).
pub fn format_value(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_and_space() {
        let a = Axis::parse("stages.G0.k=1:100:3:log").unwrap();
        let v = a.values();
        assert_eq!((v[0], v[2]), (1.0, 100.0));
        assert!((v[1] - 10.0).abs() < 1e-12);
        let b = Axis::parse("link.tau_s=1e-3:2e-3:2").unwrap();
        assert_eq!(b.values(), vec![1e-3, 2e-3]);
        for bad in [
            "k=2:1:3",
            "k=1:2:0",
            "k=1:2",
            "k=0:1:3:log",
            "k=1:2:3:cubic",
            "=1:2:3",
        ] {
            assert!(Axis::parse(bad).is_err(), "{bad}");
        }
        let g = Grid::new(vec![a, b]).unwrap();
        assert_eq!(g.len(), 6);
        assert_eq!(g.indices(3), vec![1, 1]);
    }
}
