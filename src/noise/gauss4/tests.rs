//! Gauss4 against independent implementations (rand_xoshiro, rand_distr) and against the
//! normal law (moments, Kolmogorov-Smirnov, tail and wedge frequencies, correlations). Every
//! tolerance is 5 sampling sigmas (or the KS critical value at alpha = 1e-6).

use super::*;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// A generator and the four values its lanes were seeded from (read off a clone of `rng`).
fn seeded(seed: u64) -> (Gauss4, [u64; 4]) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut copy = rng.clone();
    let g = Gauss4::new(&mut rng);
    let seeds = [(); 4].map(|_| copy.next_u64());
    // `new` consumed exactly four outputs.
    assert_eq!(rng.next_u64(), copy.next_u64());
    (g, seeds)
}

fn sample(g: &mut Gauss4, n: usize) -> Vec<f64> {
    let mut v = vec![0.0; n];
    g.fill(&mut v);
    v
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn lanes_are_rand_xoshiro_seeded_from_u64() {
    let (mut g, seeds) = seeded(20261220);
    for (j, &seed) in seeds.iter().enumerate() {
        let mut reference = Xoshiro256PlusPlus::seed_from_u64(seed);
        for k in 0..1000 {
            assert_eq!(
                next(&mut g.s, j),
                reference.next_u64(),
                "lane {j} output {k}"
            );
        }
    }
}

/// Each lane is `StandardNormal` over its own generator, bit for bit, on both paths: 1e5
/// draws a lane reach the tail (~26 expected) and the wedges (~1.5 %) many times. Both sides
/// call std's `exp`/`ln` (rand_distr through num-traits, whose `std` feature this build
/// enables); a libm-only rand_distr could differ in a tail value's last bits.
#[test]
fn lanes_are_rand_distr_standard_normal() {
    for scalar in [false, true] {
        let (g, seeds) = seeded(5);
        let mut g = if scalar { g.scalar() } else { g };
        let n = 100_000;
        let out = sample(&mut g, 4 * n);
        let mut tails = 0;
        for (j, &seed) in seeds.iter().enumerate() {
            let mut reference = Xoshiro256PlusPlus::seed_from_u64(seed);
            for i in 0..n {
                let want: f64 = StandardNormal.sample(&mut reference);
                let got = out[4 * i + j];
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "scalar {scalar} lane {j} draw {i}"
                );
                tails += usize::from(got.abs() > R);
            }
        }
        assert!(tails > 0, "the tail path was never taken");
    }
}

#[test]
fn avx2_and_scalar_paths_give_the_same_bits() {
    if !detect_avx2() {
        eprintln!("no AVX2 on this CPU: the AVX2 half is skipped");
        return;
    }
    let (g, _) = seeded(99);
    assert!(g.uses_avx2() && !g.clone().scalar().uses_avx2());
    let (mut fast, mut slow) = (g.clone(), g.scalar());
    let (mut a, mut b) = ([0.0; 256], [0.0; 256]);
    for block in 0..4000 {
        fast.fill(&mut a);
        slow.fill(&mut b);
        assert_eq!(bits(&a), bits(&b), "block {block}");
    }
    assert_eq!(fast.s, slow.s);
}

/// The stream does not depend on how it is cut into calls (lengths not multiples of 4).
#[test]
fn any_call_lengths_give_the_same_stream() {
    for scalar in [false, true] {
        let (g, _) = seeded(3);
        let g = if scalar { g.scalar() } else { g };
        let whole = sample(&mut g.clone(), 4000);
        let mut pieces = g;
        let mut joined = Vec::new();
        for len in [1, 2, 3, 0, 5, 7, 4, 256, 1, 1, 1, 1, 9, 6] {
            joined.extend(sample(&mut pieces, len));
        }
        joined.extend(sample(&mut pieces, 4000 - joined.len()));
        assert_eq!(bits(&joined), bits(&whole), "scalar {scalar}");
    }
}

#[test]
fn same_seed_same_bits_other_seed_other_numbers() {
    let a = sample(&mut seeded(1).0, 1000);
    let b = sample(&mut seeded(1).0, 1000);
    let c = sample(&mut seeded(2).0, 1000);
    assert_eq!(bits(&a), bits(&b));
    // Continuous draws of two different generators coincide with probability 0.
    assert!(a.iter().zip(&c).all(|(x, y)| x != y));
    // The lanes of one generator differ from one another too.
    assert!(a
        .chunks(4)
        .all(|g| g[0] != g[1] && g[1] != g[2] && g[2] != g[3]));
}

/// erfc(z) for z >= 0: erf from its series with positive terms,
/// erf z = 2/sqrt(pi) e^(-z^2) sum_n 2^n z^(2n+1) / (1 3 5 ... (2n+1)) (Abramowitz-Stegun
/// 7.1.6), independent of the code under test; below 1e-16 beyond z = 6.
fn erfc(z: f64) -> f64 {
    assert!(z >= 0.0);
    if z > 6.0 {
        return 0.0;
    }
    let (mut term, mut sum, mut n) = (z, z, 0.0);
    while term > 1e-17 * sum {
        n += 1.0;
        term *= 2.0 * z * z / (2.0 * n + 1.0);
        sum += term;
    }
    1.0 - 2.0 / std::f64::consts::PI.sqrt() * (-z * z).exp() * sum
}

/// The standard normal CDF.
fn phi(x: f64) -> f64 {
    let e = erfc(x.abs() / std::f64::consts::SQRT_2) / 2.0;
    if x < 0.0 {
        e
    } else {
        1.0 - e
    }
}

#[test]
fn erfc_matches_tabulated_values() {
    // Abramowitz-Stegun table 7.1. The bound is a few ulps of 1 (erfc = 1 - erf near 1).
    assert!((erfc(0.5) - 0.479_500_122_186_953_5).abs() < 1e-15);
    assert!((erfc(1.0) - 0.157_299_207_050_285_13).abs() < 1e-15);
    assert!((erfc(2.0) - 0.004_677_734_981_047_266).abs() < 1e-15);
    assert!((2.0 * phi(-2.0) - 0.045_500_263_896_358_42).abs() < 1e-15);
}

const N: usize = 4_000_000;

fn big_sample() -> Vec<f64> {
    sample(&mut seeded(11).0, N)
}

#[test]
fn moments_are_the_normal_laws() {
    let v = big_sample();
    let n = N as f64;
    let mean = v.iter().sum::<f64>() / n;
    let m2 = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let m4 = v.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
    assert!(mean.abs() < 5.0 / n.sqrt(), "mean {mean}");
    assert!((m2 - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "variance {m2}");
    let kurtosis = m4 / (m2 * m2);
    assert!(
        (kurtosis - 3.0).abs() < 5.0 * (24.0 / n).sqrt(),
        "kurtosis {kurtosis}"
    );
}

#[test]
fn kolmogorov_smirnov_against_the_normal_cdf() {
    let mut v = big_sample();
    v.sort_unstable_by(f64::total_cmp);
    let n = N as f64;
    let d = v
        .iter()
        .enumerate()
        .map(|(k, &x)| {
            let c = phi(x);
            (c - k as f64 / n).max((k + 1) as f64 / n - c)
        })
        .fold(0.0, f64::max);
    let alpha: f64 = 1e-6;
    let critical = (-(alpha / 2.0).ln() / 2.0).sqrt() / n.sqrt();
    assert!(d < critical, "KS distance {d} >= {critical}");
}

/// |x| > R (only the tail path makes these) and |x| > 2: binomial counts within 5 sigma.
#[test]
fn tail_fractions_are_the_normal_laws() {
    let v = big_sample();
    for edge in [R, 2.0] {
        let p = 2.0 * phi(-edge);
        let count = v.iter().filter(|x| x.abs() > edge).count() as f64;
        let (mean, sd) = (N as f64 * p, (N as f64 * p * (1.0 - p)).sqrt());
        assert!(
            (count - mean).abs() < 5.0 * sd,
            "beyond {edge}: {count}, expected {mean} +- {sd}"
        );
    }
}

/// Chi-square of |x| in the outer layers, where the wedges lie (0.1-wide bins from 1.5 to
/// 3.6, then one bin beyond): below its mean plus 5 of its sigmas.
#[test]
fn histogram_over_the_outer_layers() {
    let v = big_sample();
    let (lo, w, bins) = (1.5, 0.1, 21);
    let mut count = vec![0.0; bins + 1];
    for x in v.iter().map(|x| x.abs()).filter(|&a| a >= lo) {
        count[(((x - lo) / w) as usize).min(bins)] += 1.0;
    }
    let chi2: f64 = (0..=bins)
        .map(|b| {
            let a = lo + b as f64 * w;
            let p = if b == bins {
                2.0 * phi(-a)
            } else {
                2.0 * (phi(-a) - phi(-(a + w)))
            };
            let e = N as f64 * p;
            (count[b] - e).powi(2) / e
        })
        .sum();
    let dof = bins as f64; // bins + 1 cells, none fitted: the total is not fixed either
    assert!(
        chi2 < dof + 5.0 * (2.0 * dof).sqrt(),
        "chi2 {chi2} over {dof} dof"
    );
}

/// Lag-1 autocorrelation of each lane, and the correlation of every pair of lanes at the
/// same draw and at lags +-1: all within 5 / sqrt(draws per lane).
#[test]
fn lanes_are_uncorrelated() {
    let v = big_sample();
    let m = N / 4;
    let lane = |j: usize| -> Vec<f64> { v.iter().skip(j).step_by(4).copied().collect() };
    let lanes: Vec<Vec<f64>> = (0..4).map(lane).collect();
    let corr = |a: &[f64], b: &[f64]| -> f64 {
        let n = a.len().min(b.len());
        let (ma, mb) = (
            a[..n].iter().sum::<f64>() / n as f64,
            b[..n].iter().sum::<f64>() / n as f64,
        );
        let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
        for (x, y) in a[..n].iter().zip(&b[..n]) {
            sab += (x - ma) * (y - mb);
            saa += (x - ma).powi(2);
            sbb += (y - mb).powi(2);
        }
        sab / (saa * sbb).sqrt()
    };
    let bound = 5.0 / (m as f64).sqrt();
    for j in 0..4 {
        let r = corr(&lanes[j][..m - 1], &lanes[j][1..]);
        assert!(r.abs() < bound, "lane {j} lag-1 autocorrelation {r}");
        for k in 0..4 {
            if k != j {
                let same = corr(&lanes[j], &lanes[k]);
                let lag = corr(&lanes[j][..m - 1], &lanes[k][1..]);
                assert!(same.abs() < bound, "lanes {j},{k}: {same}");
                assert!(
                    lag.abs() < bound,
                    "lane {j} against lane {k} one draw later: {lag}"
                );
            }
        }
    }
}
