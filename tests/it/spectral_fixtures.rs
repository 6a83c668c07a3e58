//! Agreement with independent implementations on the same input: scipy.signal.welch
//! (1e-6 relative); for LPSD an independent straightforward numpy LPSD (1e-6 relative)
//! and the public `lpsd` package's LTPDA C core (1e-5 relative: it returns single
//! precision) at the frequencies with one segment; where a frequency has several
//! segments that package drops the first one (see make_fixtures.py, which asserts it).
//! Fixtures made by `fixtures/spectral/make_fixtures.py`.

use armlock::spectral::{lpsd, welch, Detrend, LpsdConfig, Scaling, WelchConfig, Window};
use serde_json::Value;

fn fixture(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/spectral")
        .join(name)
}

fn input() -> Vec<f64> {
    let a: ndarray::Array1<f64> = ndarray_npy::read_npy(fixture("x.npy")).unwrap();
    a.to_vec()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn window(name: &str) -> Window {
    match name {
        "boxcar" => Window::Rectangular,
        "blackmanharris" => Window::BlackmanHarris92,
        other => Window::parse(other).unwrap(),
    }
}

#[test]
fn welch_matches_scipy_to_1e_6() {
    let x = input();
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("welch.json")).unwrap()).unwrap();
    let fs = doc["fs"].as_f64().unwrap();
    let variants = doc["variants"].as_array().unwrap();
    assert!(variants.len() >= 8);
    for v in variants {
        let nper = v["nperseg"].as_u64().unwrap() as usize;
        let nover = v["noverlap"].as_u64().unwrap() as usize;
        let cfg = WelchConfig {
            nperseg: Some(nper),
            // floor(overlap * nperseg) must give scipy's noverlap exactly.
            overlap: (nover as f64 + 0.5) / nper as f64,
            window: window(v["window"].as_str().unwrap()),
            detrend: Detrend::parse(v["detrend"].as_str().unwrap()).unwrap(),
            scaling: match v["scaling"].as_str().unwrap() {
                "density" => Scaling::Density,
                _ => Scaling::Spectrum,
            },
        };
        let s = welch(&x, fs, &cfg).unwrap();
        let (f, p) = (floats(&v["f"]), floats(&v["psd"]));
        assert_eq!(s.f.len(), f.len(), "{v:?}");
        let pmax = p.iter().cloned().fold(0.0, f64::max);
        for i in 0..f.len() {
            assert!((s.f[i] - f[i]).abs() <= 1e-12 * f[i].abs().max(1.0));
            // Relative to each value; values far below the peak (rounding of the
            // detrended DC bin) relative to 1e-13 of the peak.
            let err = (s.psd[i] - p[i]).abs();
            assert!(
                err <= 1e-6 * p[i].abs() + 1e-13 * pmax,
                "{} nperseg {nper} bin {i}: {} vs scipy {}",
                v["window"],
                s.psd[i],
                p[i]
            );
        }
    }
}

#[test]
fn lpsd_matches_public_lpsd_package() {
    let x = input();
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("lpsd.json")).unwrap()).unwrap();
    let fs = doc["fs"].as_f64().unwrap();
    for run in doc["runs"].as_array().unwrap() {
        let cfg = LpsdConfig {
            jdes: run["jdes"].as_u64().unwrap() as usize,
            kdes: run["kdes"].as_u64().unwrap() as usize,
            overlap: Some(run["overlap"].as_f64().unwrap()),
            window: Window::parse(run["window"].as_str().unwrap()).unwrap(),
            detrend: Detrend::parse(run["detrend"].as_str().unwrap()).unwrap(),
            ..Default::default()
        };
        let s = lpsd(&x, fs, &cfg).unwrap();
        let f = floats(&run["f"]);
        let p_np = floats(&run["psd_numpy"]);
        let p_pk = floats(&run["psd_lpsd_package"]);
        let navg = floats(&run["navg"]);
        assert_eq!(s.f.len(), f.len(), "{}", run["window"]);
        let pmax = p_np.iter().cloned().fold(0.0, f64::max);
        let mut single = 0;
        for i in 0..f.len() {
            assert!(
                (s.f[i] / f[i] - 1.0).abs() < 1e-12,
                "f[{i}] {} vs {}",
                s.f[i],
                f[i]
            );
            assert_eq!(s.averages[i] as f64, navg[i], "segments at f[{i}]");
            let err = (s.psd[i] - p_np[i]).abs();
            assert!(
                err <= 1e-6 * p_np[i] + 1e-12 * pmax,
                "{} f {}: {} vs numpy {} (rel {})",
                run["window"],
                f[i],
                s.psd[i],
                p_np[i],
                err / p_np[i]
            );
            if s.averages[i] == 1 {
                single += 1;
                let err = (s.psd[i] - p_pk[i]).abs();
                assert!(
                    err <= 1e-5 * p_pk[i],
                    "f {}: {} vs lpsd {}",
                    f[i],
                    s.psd[i],
                    p_pk[i]
                );
            }
        }
        assert!(single >= 3);
    }
}
