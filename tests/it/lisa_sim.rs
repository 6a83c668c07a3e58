//! The LISA two-arm time-domain model (issue 11 item 6): the Lagrange fractional delay
//! against the exact delay of sinusoids (closed-form Lagrange error) and of polynomials.

use armlock::filter::lagrange::{Lagrange, LagrangeDelay, MAX_ORDER};

/// Pushes `f(n)` for `n in 0..=last` and reads the line at `delay`.
fn delayed(order: usize, delay: f64, last: usize, f: impl Fn(f64) -> f64) -> f64 {
    let mut d = LagrangeDelay::new(Lagrange::new(order).unwrap(), delay + 1.0).unwrap();
    for n in 0..=last {
        d.push(f(n as f64));
    }
    d.read(delay)
}

/// Fraction `mu` in [0, 1) of the read position for a delay `d` (samples).
fn mu_of(d: f64) -> f64 {
    d.ceil() - d
}

#[test]
fn sinusoid_error_is_within_the_lagrange_bound() {
    // Error of a cosine <= omega^(N+1)/(N+1)! |prod (mu - j)| (mean-value remainder), plus
    // rounding of the N+1-term dot product: <= 4 (N+1) eps sum |w_j| (|x_j| <= 1).
    for order in [1usize, 3, 5, 7, 15, 31] {
        for omega in [0.05, 0.2, 0.5, 1.0, 1.5] {
            for delay in [40.0, 40.1, 40.5, 40.77, 41.93] {
                let last = 300;
                let phase = 0.3;
                let got = delayed(order, delay, last, |n| (omega * n + phase).cos());
                let exact = (omega * (last as f64 - delay) + phase).cos();
                let bound = Lagrange::new(order)
                    .unwrap()
                    .error_bound(omega, mu_of(delay));
                let err = (got - exact).abs();
                let mut w = [0.0; MAX_ORDER + 1];
                Lagrange::new(order).unwrap().weights(mu_of(delay), &mut w);
                let lebesgue: f64 = w[..=order].iter().map(|x| x.abs()).sum();
                let slack = 4.0 * (order + 1) as f64 * f64::EPSILON * lebesgue;
                assert!(
                    err <= bound * (1.0 + 1e-9) + slack,
                    "order {order} omega {omega} delay {delay}: err {err:e} > bound {bound:e}"
                );
            }
        }
    }
}

#[test]
fn complex_exponential_error_approaches_the_bound_at_low_frequency() {
    // For e^{i omega t} the remainder is (i omega)^(N+1) prod(mu - j) times a B-spline average
    // of e^{i omega xi}, whose modulus is 1 - O(omega^2 N / 24): at omega N <= 0.7 the ratio
    // error / bound lies in [0.97, 1].
    for (order, omega) in [(1usize, 0.01), (3, 0.02), (5, 0.05), (7, 0.1)] {
        for delay in [30.25, 30.5, 30.8] {
            let last = 200;
            let re = delayed(order, delay, last, |n| (omega * n).cos());
            let im = delayed(order, delay, last, |n| (omega * n).sin());
            let x = omega * (last as f64 - delay);
            let err = ((re - x.cos()).powi(2) + (im - x.sin()).powi(2)).sqrt();
            let bound = Lagrange::new(order)
                .unwrap()
                .error_bound(omega, mu_of(delay));
            let r = err / bound;
            assert!(
                (0.97..=1.0 + 1e-6).contains(&r),
                "order {order} omega {omega} delay {delay}: err/bound {r}"
            );
        }
    }
}

#[test]
fn polynomials_of_degree_up_to_the_order_are_delayed_exactly() {
    for order in [1usize, 3, 7, 15, 31] {
        let l = Lagrange::new(order).unwrap();
        let h = l.half() as f64;
        for degree in [0usize, 1, order / 2, order] {
            // A fixed polynomial in t = (n - 100) / 40 with coefficients of both signs.
            let p = |n: f64| {
                let t = (n - 100.0) / 40.0;
                (0..=degree).fold(0.0, |acc, k| {
                    acc * t + (1.0 + 0.37 * k as f64) * if k % 2 == 0 { 1.0 } else { -1.0 }
                })
            };
            for delay in [h, 20.3, 20.5, 21.0, 33.71] {
                let last = 140usize;
                let got = delayed(order, delay, last, p);
                let exact = p(last as f64 - delay);
                // Rounding scale: sum |w_j p_j| over the points used.
                let mu = mu_of(delay);
                let mut w = [0.0; MAX_ORDER + 1];
                l.weights(mu, &mut w);
                let i0 = last as f64 - delay.ceil();
                let scale: f64 = (0..=order)
                    .map(|k| (w[k] * p(i0 - (h - 1.0) + k as f64)).abs())
                    .sum();
                assert!(
                    (got - exact).abs() <= 64.0 * f64::EPSILON * scale.max(1.0) * order as f64,
                    "order {order} degree {degree} delay {delay}: {got} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn long_arm_delay_line_is_allocated_once_and_delays_a_tone() {
    // LISA round trip 16.7 s at 100 kHz with a non-integer delay; a tone at 1 kHz
    // (omega = 0.063 rad/sample) is far below the order-31 error floor.
    let delay = 16.7 * 1e5 + 0.37;
    let mut d = LagrangeDelay::new(Lagrange::new(31).unwrap(), 1.7e6).unwrap();
    assert_eq!(d.capacity(), 1 << 21);
    let omega = 2.0 * std::f64::consts::PI * 1e3 / 1e5;
    let total = 1_700_000usize;
    let mut worst: f64 = 0.0;
    d.set_delay(delay);
    for n in 0..total {
        d.push((omega * n as f64).sin());
        if n as f64 > delay + 20.0 && n % 997 == 0 {
            let exact = (omega * (n as f64 - delay)).sin();
            worst = worst.max((d.read_cached() - exact).abs());
        }
    }
    assert!(worst < 1e-12, "worst error {worst:e}");
}
