//! Round trips through `RunWriter`: known frames come back exactly from `run.npz` and
//! `run.csv`, with the right names, shapes and time stamps (full rate and decimated).

use armlock::sim::output::{
    Downsample, FullRate, Manifest, RunInfo, RunWriter, WriterOptions, NPY_HEADER_LEN,
};
use armlock::sim::sink::{Frame, FrameSink, Outcome, CHANNELS, NCHAN};
use ndarray::Array1;
use ndarray_npy::NpzReader;
use std::fs::File;
use std::path::Path;

fn info(fs: f64, duration: f64) -> RunInfo {
    RunInfo {
        model: "synthetic".into(),
        seed: 7,
        sample_rate_hz: fs,
        duration_requested_s: duration,
        ..Default::default()
    }
}

fn read(dir: &Path, name: &str) -> Vec<f64> {
    let mut z = NpzReader::new(File::open(dir.join("run.npz")).unwrap()).unwrap();
    let a: Array1<f64> = z.by_name(name).unwrap();
    a.to_vec()
}

/// Awkward but exactly representable values: signs, tiny and huge magnitudes, non-dyadic.
fn frame(n: u64) -> Frame {
    let x = n as f64;
    let mut f = [0.0; NCHAN];
    for (i, v) in f.iter_mut().enumerate() {
        *v = match i % 4 {
            0 => x * 1.25e6 + i as f64,
            1 => -(x + 0.1) * 1e-300,
            2 => (x * 0.37 + i as f64).sin() * 4.6e7,
            _ => 1.0 / (x + 3.0),
        };
    }
    f
}

#[test]
fn full_rate_npz_and_csv_round_trip_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let fs = 4000.0;
    let n = 20_000u64; // several blocks and a partial one
    let opts = WriterOptions {
        csv: true,
        ..Default::default()
    };
    let mut w = RunWriter::create(dir.path(), info(fs, n as f64 / fs), FullRate, opts).unwrap();
    for k in 0..n {
        w.push(&frame(k)).unwrap();
    }
    let m = w.finish(&Ok(Outcome::Completed)).unwrap();
    assert!(m.completed);
    assert_eq!(m.status, "complete");
    assert_eq!(m.samples_saved, n);
    assert_eq!(m.samples_simulated, n);
    assert_eq!(m.save_rate_hz, fs);
    assert!(!dir.path().join("parts").exists());

    // Names and shapes.
    let mut z = NpzReader::new(File::open(dir.path().join("run.npz")).unwrap()).unwrap();
    let mut names = z.names().unwrap();
    names.sort();
    let mut expected: Vec<String> = std::iter::once("t")
        .chain(CHANNELS)
        .map(String::from)
        .collect();
    expected.sort();
    assert_eq!(names, expected);

    let t = read(dir.path(), "t");
    assert_eq!(t.len(), n as usize);
    for (k, &tk) in t.iter().enumerate() {
        assert_eq!(tk, k as f64 / fs);
    }
    for (i, name) in CHANNELS.iter().enumerate() {
        let a = read(dir.path(), name);
        assert_eq!(a.len(), n as usize, "{name}");
        for (k, &v) in a.iter().enumerate() {
            assert_eq!(v.to_bits(), frame(k as u64)[i].to_bits(), "{name}[{k}]");
        }
    }

    // CSV: header with units, then the same values, exactly.
    let mut r = csv::Reader::from_path(dir.path().join("run.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "t [s]");
    assert_eq!(header[1], "master [Hz]");
    assert_eq!(header.len(), NCHAN + 1);
    let mut rows = 0u64;
    for (k, rec) in r.records().enumerate() {
        let rec = rec.unwrap();
        let v: Vec<f64> = rec.iter().map(|s| s.parse().unwrap()).collect();
        assert_eq!(v[0], k as f64 / fs);
        let f = frame(k as u64);
        for i in 0..NCHAN {
            assert_eq!(v[i + 1].to_bits(), f[i].to_bits(), "csv row {k} col {i}");
        }
        rows += 1;
    }
    assert_eq!(rows, n);

    // The manifest on disk is the one returned.
    let on_disk = Manifest::read(&dir.path().join("manifest.json")).unwrap();
    // (floats in JSON need not round-trip in the last bit; compare what is exact)
    assert_eq!(on_disk.status, m.status);
    assert_eq!(on_disk.samples_saved, m.samples_saved);
    assert_eq!(on_disk.info, m.info);
    assert_eq!(on_disk.channels.len(), NCHAN + 1);
    assert_eq!(on_disk.channels[0].name, "t");
    assert_eq!(on_disk.channels[0].unit, "s");
}

/// A moving average over `r` samples, output every `r`: an FIR of linear phase, so its delay
/// is exactly `(r - 1) / 2` samples and its response to `sin(w t)` is known in closed form.
struct Boxcar {
    r: usize,
    k: usize,
    acc: Frame,
    out: Frame,
    fs: f64,
}

impl Downsample for Boxcar {
    fn push<'a>(&'a mut self, frame: &'a Frame) -> Option<&'a Frame> {
        for (a, x) in self.acc.iter_mut().zip(frame) {
            *a += x;
        }
        self.k += 1;
        if self.k == self.r {
            for (o, a) in self.out.iter_mut().zip(self.acc.iter_mut()) {
                *o = *a / self.r as f64;
                *a = 0.0;
            }
            self.k = 0;
            Some(&self.out)
        } else {
            None
        }
    }
    fn rate_out(&self, fs_in: f64) -> f64 {
        fs_in / self.r as f64
    }
    fn delay_s(&self) -> f64 {
        (self.r as f64 - 1.0) / 2.0 / self.fs
    }
}

#[test]
fn decimated_time_stamps_carry_the_decimator_delay() {
    let dir = tempfile::tempdir().unwrap();
    let fs = 4000.0;
    let r = 400; // to 10 Hz
    let f0 = 0.37; // a slow sine, well inside the passband
    let w0 = 2.0 * std::f64::consts::PI * f0;
    let n = 200_000u64;
    let down = Boxcar {
        r,
        k: 0,
        acc: [0.0; NCHAN],
        out: [0.0; NCHAN],
        fs,
    };
    let mut w =
        RunWriter::create(dir.path(), info(fs, 50.0), down, WriterOptions::default()).unwrap();
    for k in 0..n {
        let s = (w0 * k as f64 / fs).sin();
        w.push(&[s; NCHAN]).unwrap();
    }
    let m = w.finish(&Ok(Outcome::Completed)).unwrap();
    assert_eq!(m.samples_saved, n / r as u64);
    assert_eq!(m.save_rate_hz, 10.0);
    assert_eq!(m.decimator_delay_s, (r as f64 - 1.0) / 2.0 / fs);
    let t = read(dir.path(), "t");
    let y = read(dir.path(), "master");
    // Mean of sin over r samples centred on t: amplitude sin(w r/2fs) / (r sin(w/2fs)).
    let h = w0 / (2.0 * fs);
    let gain = (h * r as f64).sin() / (r as f64 * h.sin());
    let mut worst: f64 = 0.0;
    for (tk, yk) in t.iter().zip(&y) {
        worst = worst.max((yk - gain * (w0 * tk).sin()).abs());
    }
    // Rounding only: sums of 400 terms of size 1.
    assert!(worst < 1e-12, "worst {worst}");
    // Without the delay the phase error would be w0 * delay ~ 1e-3: far above the bound.
    assert!(w0 * m.decimator_delay_s > 1e-4);
}

#[test]
fn npy_header_is_fixed_size_and_numpy_shaped() {
    for len in [0u64, 1, 123_456_789, u64::MAX] {
        let h = armlock::sim::output::npy_header(len);
        assert_eq!(h.len(), NPY_HEADER_LEN);
        assert_eq!(&h[..6], b"\x93NUMPY");
        assert_eq!(
            u16::from_le_bytes([h[8], h[9]]) as usize + 10,
            NPY_HEADER_LEN
        );
        let text = std::str::from_utf8(&h[10..]).unwrap();
        assert!(text.contains(&format!("'shape': ({len},)")), "{text}");
        assert!(text.ends_with('\n'));
    }
}

#[test]
fn filter_decimator_time_stamps_match_a_slow_sine() {
    use armlock::sim::output::Decimate;
    let dir = tempfile::tempdir().unwrap();
    let fs = 4000.0;
    let f0 = 1.3; // inside the passband (0.4 * 10 Hz = 4 Hz)
    let w0 = 2.0 * std::f64::consts::PI * f0;
    let down = Decimate::new(fs, 10.0).unwrap();
    let delay = down.decimator().delay_s();
    let mut w =
        RunWriter::create(dir.path(), info(fs, 100.0), down, WriterOptions::default()).unwrap();
    let n = 400_000u64;
    for k in 0..n {
        let s = (w0 * k as f64 / fs).sin();
        w.push(&[s; NCHAN]).unwrap();
    }
    let m = w.finish(&Ok(Outcome::Completed)).unwrap();
    assert_eq!(m.samples_saved, n / 400);
    assert_eq!(m.decimator_delay_s, delay);
    let t = read(dir.path(), "t");
    let y = read(dir.path(), "doppler");
    for (k, tk) in t.iter().enumerate() {
        assert_eq!(*tk, (400 * k + 399) as f64 / fs - delay);
    }
    // Passband ripple 0.01 dB: |gain - 1| <= 1.2e-3; a time-stamp error dt adds w0 * dt.
    // Skip the start-up transient (the filter's span, twice its delay).
    let bound = 10f64.powf(0.01 / 20.0) - 1.0 + 1e-5;
    let mut worst: f64 = 0.0;
    for (tk, yk) in t.iter().zip(&y).filter(|(tk, _)| **tk > 2.0 * delay + 1.0) {
        worst = worst.max((yk - (w0 * tk).sin()).abs());
    }
    assert!(worst < bound, "worst {worst} > {bound}");
    // Forgetting the delay would be an error of w0 * delay, far above the bound.
    assert!(
        w0 * delay > 10.0 * bound,
        "delay {delay} s too small to test"
    );
}
