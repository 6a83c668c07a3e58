//! Checks for what the file split moved or fixed: one `bessel_i0` (any argument, against an
//! independent integral), the Kaiser window at huge beta and its limit, and the run-file
//! reader (a `.npy` header's shape is checked against the bytes present).

use armlock::filter::{bessel_i0, bessel_i0e};
use armlock::sim::output::{
    npy_header, read_npy, read_npy_bytes, FullRate, RunData, RunInfo, RunWriter, WriterOptions,
};
use armlock::sim::sink::{FrameSink, Outcome, CHANNELS};
use armlock::spectral::Window;
use std::process::Command;

/// `exp(-x) I0(x) = (1/2pi) int_0^2pi exp(x (cos t - 1)) dt` (with `cos t - 1` written as
/// `-2 sin^2(t/2)`, free of cancellation) by the trapezoid rule, which
/// converges exponentially for a smooth periodic integrand: 40 000 points resolve the peak
/// (width `1/sqrt(x)`) with more than 10 points up to x = 1e6.
fn i0e_integral(x: f64) -> f64 {
    let n = 40_000;
    let h = 2.0 * std::f64::consts::PI / n as f64;
    (0..n)
        .map(|k| {
            let s = (0.5 * k as f64 * h).sin();
            (-2.0 * x * s * s).exp()
        })
        .sum::<f64>()
        / n as f64
}

#[test]
fn bessel_i0_known_values_and_integral() {
    assert_eq!(bessel_i0(0.0), 1.0);
    // Abramowitz & Stegun table 9.8 / scipy.special.i0.
    for (x, want) in [(1.0, 1.2660658777520082), (10.0, 2815.716628466254)] {
        let got = bessel_i0(x);
        assert!(
            (got / want - 1.0).abs() < 4e-16,
            "I0({x}) = {got}, want {want}"
        );
        assert_eq!(bessel_i0(-x), got, "I0 is even");
    }
    // Both branches (series up to 50, asymptotic above) against the integral, to 1e-12: the
    // plain 40 000-term sum's rounding is bounded by N eps = 4e-12 (measured: 1e-13 at 1e6).
    for x in [
        0.5, 3.0, 20.0, 49.9, 50.1, 60.0, 100.0, 400.0, 700.0, 1e3, 1e4, 1e6,
    ] {
        let (got, want) = (bessel_i0e(x), i0e_integral(x));
        assert!(
            (got / want - 1.0).abs() < 1e-12,
            "exp(-x) I0({x}) = {got}, integral {want}"
        );
    }
    // The asymptotic law: exp(-x) I0(x) sqrt(2 pi x) = 1 + 1/(8x) + 9/(128 x^2) + O(x^-3).
    for x in [1e3, 1e5, 1e8] {
        let s = bessel_i0e(x) * (2.0 * std::f64::consts::PI * x).sqrt();
        let law = 1.0 + 1.0 / (8.0 * x) + 9.0 / (128.0 * x * x);
        // The next term is 225/(3072 x^3); rounding adds a few 1e-16.
        assert!(
            (s - law).abs() < 0.1 / x.powi(3) + 5e-16,
            "x = {x}: {s} vs {law}"
        );
    }
    // Where I0 itself overflows it says so (inf), and never hangs or gives NaN.
    assert!(bessel_i0(700.0).is_finite());
    assert_eq!(bessel_i0(800.0), f64::INFINITY);
    assert_eq!(bessel_i0e(f64::INFINITY), 0.0);
    assert!(bessel_i0(f64::NAN).is_nan());
}

/// The Kaiser window at betas that used to hang (1000) or give NaN (750): finite, peak 1 at
/// the centre, symmetric, and equal to the closed form through the integral above.
#[test]
fn kaiser_window_any_beta() {
    for beta in [9.0, 49.9, 50.1, 750.0, 1000.0] {
        let w = Window::parse(&format!("kaiser:{beta}")).unwrap();
        let n = 256;
        let mut v = vec![0.0; n];
        w.fill(&mut v);
        assert!(
            v.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)),
            "{beta}"
        );
        assert_eq!(v[n / 2], 1.0, "periodic window's centre");
        for k in 1..n {
            assert_eq!(v[k], v[n - k], "beta {beta}: symmetry at {k}");
        }
        // Closed form of the periodic window (the symmetric n+1 point one, truncated).
        let alpha = n as f64 / 2.0;
        for (i, &got) in v.iter().enumerate().step_by(7) {
            let r = (i as f64 - alpha) / alpha;
            let a = beta * (1.0 - r * r).sqrt();
            let want = i0e_integral(a) / i0e_integral(beta) * (a - beta).exp();
            assert!(
                (got - want).abs() <= 1e-12 * want + 1e-300,
                "beta {beta}, sample {i}: {got} vs {want}"
            );
        }
    }
    // The two branches of the taper meet at beta = 50.
    let fill = |b: f64| {
        let mut v = vec![0.0; 64];
        Window::Kaiser(b).fill(&mut v);
        v
    };
    let (lo, hi) = (fill(50.0), fill(50.0 + 1e-9));
    for (a, b) in lo.iter().zip(&hi) {
        assert!((a - b).abs() <= 1e-8 * a + 1e-300, "{a} vs {b}");
    }
}

#[test]
fn kaiser_beta_limit_is_an_error_naming_the_option() {
    assert!(Window::parse(&format!("kaiser:{}", Window::MAX_KAISER_BETA)).is_ok());
    for bad in ["kaiser:1000.5", "kaiser:1e6", "kaiser:-1", "kaiser:nan"] {
        let e = Window::parse(bad).unwrap_err().to_string();
        assert!(e.contains("--window") && e.contains("1000"), "{bad}: {e}");
    }
}

/// A `.npy` file of `data` with a header claiming `claimed` elements.
fn npy(claimed: u64, data: &[f64]) -> Vec<u8> {
    let mut b = npy_header(claimed).to_vec();
    for x in data {
        b.extend(x.to_le_bytes());
    }
    b
}

#[test]
fn npy_shape_is_checked_against_the_file_size() {
    let x = [1.0, -2.5, 3.25e-7, f64::MAX];
    assert_eq!(read_npy_bytes(&npy(4, &x), "ok.npy").unwrap(), x);
    // One element short, and the 200-byte file claiming 1e11 elements (800 GB).
    let e = read_npy_bytes(&npy(5, &x), "short.npy")
        .unwrap_err()
        .to_string();
    assert!(e.contains("short.npy") && e.contains("5 elements"), "{e}");
    let mut huge = npy(100_000_000_000, &[]);
    huge.resize(200, 0);
    assert_eq!(huge.len(), 200);
    let e = read_npy_bytes(&huge, "huge.npy").unwrap_err().to_string();
    assert!(
        e.contains("100000000000 elements") && e.contains("72 bytes"),
        "{e}"
    );
    // A shape whose byte count overflows u64.
    let over = npy(u64::MAX / 2, &x);
    assert!(read_npy_bytes(&over, "over.npy").is_err());
    // f4 data, written by hand: numpy's header for '<f4' and shape (2,).
    let dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }";
    let mut f4 = b"\x93NUMPY\x01\x00".to_vec();
    let pad = 64 - (10 + dict.len() + 1) % 64;
    f4.extend(((dict.len() + pad + 1) as u16).to_le_bytes());
    f4.extend(dict.bytes());
    f4.extend(std::iter::repeat_n(b' ', pad));
    f4.push(b'\n');
    f4.extend(0.5f32.to_le_bytes());
    f4.extend((-4.0f32).to_le_bytes());
    assert_eq!(read_npy_bytes(&f4, "f4.npy").unwrap(), vec![0.5, -4.0]);
    // Not .npy at all, and a 2-D shape.
    assert!(read_npy_bytes(b"hello world, not numpy", "t.npy").is_err());
    let mut two_d = npy(4, &x);
    let at = two_d.windows(4).position(|w| w == b"(4,)").unwrap();
    two_d[at..at + 4].copy_from_slice(b"(2,2");
    two_d[at + 4] = b')';
    assert!(read_npy_bytes(&two_d, "2d.npy").is_err());
}

#[test]
fn asd_cli_on_a_lying_npy_and_a_huge_kaiser_beta() {
    let dir = tempfile::tempdir().unwrap();
    let mut huge = npy(100_000_000_000, &[]);
    huge.resize(200, 0);
    let bad = dir.path().join("huge.npy");
    std::fs::write(&bad, &huge).unwrap();
    assert!(read_npy(&bad).is_err());
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_armlock"))
            .arg("asd")
            .args(args)
            .output()
            .unwrap()
    };
    let out = dir.path().join("out");
    let o = run(&[
        bad.to_str().unwrap(),
        "--rate",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("huge.npy") && err.contains("elements"),
        "{err}"
    );
    // A real series with the window that used to hang.
    let x: Vec<f64> = (0..4096)
        .map(|i| ((i * 7919) % 1000) as f64 - 499.5)
        .collect();
    let good = dir.path().join("x.npy");
    std::fs::write(&good, npy(x.len() as u64, &x)).unwrap();
    let args = |w: &'static str| {
        vec![
            good.to_str().unwrap().to_string(),
            "--rate".into(),
            "1".into(),
            "--window".into(),
            w.to_string(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ]
    };
    let a = args("kaiser:1000");
    let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = args("kaiser:5000");
    let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--window") && err.contains("1000"), "{err}");
}

/// A run written by the writer, read back by [`RunData`] and by ndarray-npy's reader (an
/// independent implementation): the same arrays, bit for bit.
#[test]
fn run_data_reads_what_the_writer_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let info = RunInfo {
        model: "demo".into(),
        sample_rate_hz: 100.0,
        duration_requested_s: 1.0,
        ..Default::default()
    };
    let mut w = RunWriter::create(dir.path(), info, FullRate, WriterOptions::default()).unwrap();
    for n in 0..300 {
        let mut f = [0.0; 8];
        for (c, v) in f.iter_mut().enumerate() {
            *v = (n as f64 * 0.37 + c as f64).sin() * 10f64.powi(c as i32);
        }
        w.push(&f).unwrap();
    }
    w.finish(&Ok(Outcome::Completed)).unwrap();
    let mut run = RunData::load(dir.path()).unwrap();
    assert_eq!(run.manifest.samples_saved, 300);
    let names = run.names().to_vec();
    assert!(names.iter().any(|n| n == "t"));
    let f = std::fs::File::open(dir.path().join("run.npz")).unwrap();
    let mut z = ndarray_npy::NpzReader::new(f).unwrap();
    for name in &names {
        let ours = run.channel(name).unwrap();
        let theirs: ndarray::Array1<f64> = z.by_name(&format!("{name}.npy")).unwrap();
        assert_eq!(ours, theirs.to_vec(), "{name}");
    }
    for c in CHANNELS {
        if names.iter().any(|n| n == c) {
            assert_eq!(run.channel(c).unwrap().len(), 300);
        }
    }
    let e = run.channel("nope").unwrap_err().to_string();
    assert!(e.contains("no array `nope`") && e.contains("master"), "{e}");
}
