//! TEMPORARY stand-ins for `crate::filter::{System, SystemState, Method}` and
//! `crate::noise::{stream_rng, PowerLawNoise}` with the signatures the filter branch
//! promises, so the models can be written and tested before it lands. Deleted on merge.
//! Only real roots; bilinear transform without prewarping.

use crate::lti::Lti;
use crate::{Error, Result};
use num_complex::Complex64;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy)]
pub enum Method {
    Bilinear,
}

#[derive(Debug, Clone, Copy)]
struct Sec {
    b0: f64,
    b1: f64,
    a1: f64,
}

#[derive(Debug, Clone)]
enum Stage {
    Sec(Sec),
    Par(Vec<System>),
}

#[derive(Debug, Clone)]
pub struct System {
    k: f64,
    stages: Vec<Stage>,
    nstate: usize,
    fs: f64,
}

#[derive(Debug, Clone)]
pub struct SystemState {
    s: Vec<f64>,
}

fn collect(lti: &Lti, k: &mut f64, z: &mut Vec<f64>, p: &mut Vec<f64>, par: &mut Vec<Lti>) {
    match lti {
        Lti::Zpk {
            k: kk,
            zeros,
            poles,
        } => {
            *k *= kk;
            z.extend(zeros.iter().map(|c| c.re));
            p.extend(poles.iter().map(|c| c.re));
        }
        Lti::Product(v) => v.iter().for_each(|x| collect(x, k, z, p, par)),
        Lti::Sum(_) => par.push(lti.clone()),
    }
}

impl System {
    pub fn from_lti(lti: &Lti, fs: f64, _m: Method) -> Result<System> {
        let c = 2.0 * fs;
        let mut k = 1.0;
        let (mut z, mut p, mut par) = (vec![], vec![], vec![]);
        collect(lti, &mut k, &mut z, &mut p, &mut par);
        if z.len() > p.len() {
            return Err(Error::failed("stand-in: improper system"));
        }
        let mut stages = vec![];
        for s in par {
            let Lti::Sum(b) = s else { unreachable!() };
            let branches = b
                .iter()
                .map(|x| System::from_lti(x, fs, _m))
                .collect::<Result<Vec<_>>>()?;
            stages.push(Stage::Par(branches));
        }
        for (i, &pp) in p.iter().enumerate() {
            let a1 = -(c + pp) / (c - pp);
            let sec = match z.get(i) {
                Some(&zz) => Sec {
                    b0: (c - zz) / (c - pp),
                    b1: -(c + zz) / (c - pp),
                    a1,
                },
                None => Sec {
                    b0: 1.0 / (c - pp),
                    b1: 1.0 / (c - pp),
                    a1,
                },
            };
            stages.push(Stage::Sec(sec));
        }
        let nstate = stages
            .iter()
            .map(|s| match s {
                Stage::Sec(_) => 1,
                Stage::Par(v) => v.iter().map(|b| b.nstate).sum(),
            })
            .sum();
        Ok(System {
            k,
            stages,
            nstate,
            fs,
        })
    }

    pub fn state(&self) -> SystemState {
        SystemState {
            s: vec![0.0; self.nstate],
        }
    }

    pub fn feedthrough(&self) -> f64 {
        let mut d = self.k;
        for s in &self.stages {
            d *= match s {
                Stage::Sec(x) => x.b0,
                Stage::Par(v) => v.iter().map(|b| b.feedthrough()).sum(),
            };
        }
        d
    }

    fn run(&self, s: &mut [f64], u: f64, update: bool) -> f64 {
        let mut x = u;
        let mut i = 0;
        for st in &self.stages {
            match st {
                Stage::Sec(c) => {
                    let y = c.b0 * x + s[i];
                    if update {
                        s[i] = c.b1 * x - c.a1 * y;
                    }
                    x = y;
                    i += 1;
                }
                Stage::Par(v) => {
                    let mut y = 0.0;
                    for b in v {
                        y += b.run(&mut s[i..i + b.nstate], x, update);
                        i += b.nstate;
                    }
                    x = y;
                }
            }
        }
        self.k * x
    }

    pub fn free_output(&self, st: &SystemState) -> f64 {
        let mut s = st.s.clone();
        self.run(&mut s, 0.0, false)
    }

    pub fn step(&self, st: &mut SystemState, u: f64) -> f64 {
        self.run(&mut st.s, u, true)
    }

    pub fn response_hz(&self, f: f64) -> Complex64 {
        let q = Complex64::from_polar(1.0, -2.0 * PI * f / self.fs);
        let mut h = Complex64::new(self.k, 0.0);
        for s in &self.stages {
            h *= match s {
                Stage::Sec(c) => (c.b0 + c.b1 * q) / (1.0 + c.a1 * q),
                Stage::Par(v) => v.iter().map(|b| b.response_hz(f)).sum(),
            };
        }
        h
    }
}

pub fn stream_rng(seed: u64, stream: u64) -> Xoshiro256PlusPlus {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    for _ in 0..stream {
        r.jump();
    }
    r
}

#[derive(Debug, Clone)]
pub struct PowerLawNoise {
    sigma: f64,
    exponent: f64,
}

pub struct NoiseState {
    rng: Xoshiro256PlusPlus,
    prev: f64,
}

impl PowerLawNoise {
    pub fn new(asd_at_1hz: f64, exponent: f64, fs: f64) -> PowerLawNoise {
        let w = 2.0 * PI / fs;
        let sigma = asd_at_1hz * (fs / 2.0).sqrt() * w.powf(-exponent);
        PowerLawNoise { sigma, exponent }
    }
    pub fn state(&self, rng: Xoshiro256PlusPlus) -> NoiseState {
        NoiseState { rng, prev: 0.0 }
    }
    #[inline]
    pub fn sample(&self, st: &mut NoiseState) -> f64 {
        use rand::RngExt;
        let w: f64 = self.sigma * st.rng.sample::<f64, _>(rand_distr::StandardNormal);
        if self.exponent < 0.0 {
            st.prev += w;
            st.prev
        } else if self.exponent > 0.0 {
            let y = w - st.prev;
            st.prev = w;
            y
        } else {
            w
        }
    }
}
