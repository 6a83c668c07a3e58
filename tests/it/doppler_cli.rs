//! `armlock doppler` end to end on the embedded day: files, summary, spectra.

use std::process::Command;

#[test]
fn doppler_command_writes_everything() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d");
    let o = Command::new(env!("CARGO_BIN_EXE_armlock"))
        .args(["doppler", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("peak to peak"), "{stdout}");
    for f in [
        "doppler.npz",
        "doppler.csv",
        "summary.json",
        "doppler_asd.csv",
        "doppler_asd.svg",
        "doppler_asd.png",
        "doppler_series.svg",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let p2p = s["summary"]["round_trip_p2p_hz"].as_f64().unwrap();
    assert!((7.1e6..7.5e6).contains(&p2p));
    assert_eq!(s["reader"]["records"].as_u64(), Some(8640));

    // The npz holds every stage.
    use ndarray::Array1;
    use ndarray_npy::NpzReader;
    let mut npz = NpzReader::new(std::fs::File::open(out.join("doppler.npz")).unwrap()).unwrap();
    let one: Array1<f64> = npz.by_name("doppler_one_way").unwrap();
    let rt: Array1<f64> = npz.by_name("doppler_round_trip").unwrap();
    let raw: Array1<f64> = npz.by_name("doppler_raw").unwrap();
    let range: Array1<f64> = npz.by_name("range").unwrap();
    let rate: Array1<f64> = npz.by_name("range_rate").unwrap();
    assert_eq!(range.len(), 8640);
    assert_eq!(rate.len(), 8639);
    assert_eq!(raw.len(), one.len() + 127, "FIR edges trimmed");
    assert!(one.iter().zip(&rt).all(|(a, b)| *b == 2.0 * a));

    // Parseval: the prewhitened one-sided ASD integrates to the variance of the filtered
    // one-way Doppler. Welch removes each 13 107 s segment's mean, so the very slowest content
    // is missing from the integral; the bound (5 %) allows for that and for Hann's bias.
    let text = std::fs::read_to_string(out.join("doppler_asd.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let df = rows[1][0] - rows[0][0];
    let power: f64 = rows.iter().map(|r| r[2] * r[2] * df).sum();
    let n = one.len() as f64;
    let mean = one.sum() / n;
    let var = one.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    assert!(
        (power / var - 1.0).abs() < 0.05,
        "integral {power} vs variance {var}"
    );
}
