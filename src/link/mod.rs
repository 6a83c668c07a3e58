//! The link between the spacecraft: light-travel delay and the Doppler input.

pub mod delay;
pub mod doppler;
pub mod readers;

use crate::{Error, Result};

/// A uniformly sampled **one-way** Doppler shift (Hz) between the spacecraft, starting at
/// `t = 0`. The round-trip Doppler is twice the one-way shift.
#[derive(Debug, Clone, PartialEq)]
pub struct DopplerSeries {
    /// Sample interval (s).
    pub dt: f64,
    /// One-way Doppler shift (Hz) at `t = i * dt`.
    pub one_way_hz: Vec<f64>,
    /// Where the series came from (file name, "embedded GRACE 2010-07-27", ...), for manifests.
    pub source: String,
}

impl DopplerSeries {
    /// Time of the last sample (s).
    pub fn duration(&self) -> f64 {
        self.dt * (self.one_way_hz.len().saturating_sub(1)) as f64
    }

    /// One-way Doppler at time `t` by linear interpolation; `None` outside `[0, duration]`.
    pub fn one_way_at(&self, t: f64) -> Option<f64> {
        let n = self.one_way_hz.len();
        if n == 0 || !(0.0..=self.duration()).contains(&t) {
            return None;
        }
        let x = t / self.dt;
        let i = (x.floor() as usize).min(n - 1);
        if i + 1 >= n {
            return Some(self.one_way_hz[n - 1]);
        }
        let a = x - i as f64;
        Some(self.one_way_hz[i] + a * (self.one_way_hz[i + 1] - self.one_way_hz[i]))
    }

    /// An error unless the series covers `[start, start + length]` seconds.
    pub fn check_covers(&self, start: f64, length: f64) -> Result<()> {
        if start < 0.0 || start + length > self.duration() + 1e-9 {
            return Err(Error::input(
                self.source.clone(),
                format!(
                    "Doppler data covers 0 to {:.1} s, but the run needs {:.1} to {:.1} s \
                     (a run longer than the data is an error, not a wrap)",
                    self.duration(),
                    start,
                    start + length
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_interpolation_and_range() {
        let d = DopplerSeries {
            dt: 0.1,
            one_way_hz: vec![0.0, 1.0, 3.0],
            source: "test".into(),
        };
        assert_eq!(d.one_way_at(0.05), Some(0.5));
        assert!((d.one_way_at(0.15).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(d.one_way_at(0.2), Some(3.0));
        assert_eq!(d.one_way_at(0.21), None);
        assert!(d.check_covers(0.0, 0.2).is_ok());
        assert!(d.check_covers(0.1, 0.2).is_err());
    }
}
