//! A model of another width (3 channels) through the generic core, the decimator and the
//! writer.

use super::output::{Decimate, Downsample, RunInfo, RunWriter, WriterOptions};
use super::sink::{ChannelSet, Control, Outcome};
use super::{drive, Model, SimConfig, SimModel};
use crate::lti::Lti;
use std::f64::consts::PI;

/// A 1 Hz tone in the decimated band.
const F0: f64 = 1.0;

/// Channels: a constant 1, a tone at `F0`, the Doppler input.
struct Tones {
    fs: f64,
}

impl SimModel<3> for Tones {
    type State = u64;
    const CHANNELS: ChannelSet<3> = ChannelSet {
        names: ["one", "tone", "doppler_in"],
        units: ["Hz", "Hz", "Hz"],
        guarded: &[0],
    };
    fn state(&self, _seed: u64) -> u64 {
        0
    }
    fn beat_doppler(&self, _st: &u64, d: f64) -> f64 {
        d
    }
    fn tick<const CLOSED: bool>(&self, n: &mut u64, d: f64, _hold: f64) -> [f64; 3] {
        let t = *n as f64 / self.fs;
        *n += 1;
        [1.0, (2.0 * PI * F0 * t).sin(), d]
    }
}

fn config(duration_s: f64) -> SimConfig {
    let mut cfg = SimConfig::new(Model::Econ, Lti::gain(0.5));
    cfg.duration_s = duration_s;
    cfg
}

fn read(dir: &std::path::Path, name: &str) -> Vec<f64> {
    let f = std::fs::File::open(dir.join("run.npz")).unwrap();
    let mut z = ndarray_npy::NpzReader::new(f).unwrap();
    let a: ndarray::Array1<f64> = z.by_name(name).unwrap();
    a.to_vec()
}

#[test]
fn three_channel_model_runs_through_decimator_and_writer() {
    let cfg = config(30.0);
    let model = Tones {
        fs: cfg.sample_rate_hz,
    };
    let dir = tempfile::tempdir().unwrap();
    let info = RunInfo {
        model: "tones".into(),
        sample_rate_hz: cfg.sample_rate_hz,
        duration_requested_s: cfg.duration_s,
        ..Default::default()
    };
    let down = Decimate::<3>::with_width(cfg.sample_rate_hz, 10.0).unwrap();
    let delay = Downsample::<3>::delay_s(&down);
    let mut w = RunWriter::create_for(
        dir.path(),
        info,
        down,
        WriterOptions::default(),
        &Tones::CHANNELS,
    )
    .unwrap();
    let r = drive(&model, &cfg, 1, &mut w, Control::default());
    assert_eq!(r.as_ref().ok(), Some(&Outcome::Completed));
    let m = w.finish(&r).unwrap();
    let names: Vec<&str> = m.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["t", "one", "tone", "doppler_in"]);
    let n_out = (cfg.samples() as f64 * 10.0 / cfg.sample_rate_hz) as usize;
    assert_eq!(m.samples_saved as usize, n_out);
    let (t, one, tone) = (
        read(dir.path(), "t"),
        read(dir.path(), "one"),
        read(dir.path(), "tone"),
    );
    assert_eq!(t.len(), n_out);
    // Timing: outputs at the last input of each period, less the group delay.
    for (k, &tk) in t.iter().enumerate() {
        let want = ((k + 1) as f64 * cfg.sample_rate_hz / 10.0 - 1.0) / cfg.sample_rate_hz - delay;
        assert!((tk - want).abs() < 1e-9, "{k}: {tk} {want}");
    }
    // Once the filters are full (the symmetric impulse response spans twice the delay, so
    // from t > delay on it sees no start-up): unit DC gain, and the tone in the passband
    // (flat within 0.01 dB = 1.2e-3) at the delay-corrected time stamp.
    let settled = t.iter().position(|&x| x > delay).unwrap();
    assert!(settled < n_out / 2, "{delay} s");
    for k in settled..t.len() {
        assert!((one[k] - 1.0).abs() < 1e-9, "{k}: {}", one[k]);
        let want = (2.0 * PI * F0 * t[k]).sin();
        assert!((tone[k] - want).abs() < 1.5e-3, "{k}: {} {want}", tone[k]);
    }
    // The same frames, padded to the 8-wide path (AVX2 where available), give the same
    // bits: the widths share no code path but the per-channel arithmetic.
    let mut wide = Decimate::new(cfg.sample_rate_hz, 10.0).unwrap();
    let mut st = model.state(1);
    let mut k = 0;
    for _ in 0..cfg.samples() {
        let f = model.tick::<false>(&mut st, 0.0, 0.0);
        let mut g = [0.0; 8];
        g[..3].copy_from_slice(&f);
        if let Some(y) = wide.push(&g) {
            assert_eq!(y[0].to_bits(), one[k].to_bits(), "{k}");
            assert_eq!(y[1].to_bits(), tone[k].to_bits(), "{k}");
            k += 1;
        }
    }
    assert_eq!(k, n_out);
}

#[test]
fn guarded_channel_of_another_width_stops_the_run() {
    let mut cfg = config(1.0);
    cfg.guard_hz = 0.5;
    let model = Tones {
        fs: cfg.sample_rate_hz,
    };
    let mut sink = super::sink::VecSink::<3>::default();
    let r = drive(&model, &cfg, 1, &mut sink, Control::default()).unwrap();
    assert_eq!(
        r,
        Outcome::Diverged {
            at_s: 0.0,
            value_hz: 1.0
        }
    );
    assert_eq!(sink.frames.len(), 1, "the diverging frame is pushed first");
}

/// `Tones` that declares it takes no single-arm Doppler.
struct OwnDoppler(Tones);

impl SimModel<3> for OwnDoppler {
    type State = u64;
    const CHANNELS: ChannelSet<3> = Tones::CHANNELS;
    const SINGLE_ARM_DOPPLER: bool = false;
    fn state(&self, seed: u64) -> u64 {
        self.0.state(seed)
    }
    fn beat_doppler(&self, st: &u64, d: f64) -> f64 {
        self.0.beat_doppler(st, d)
    }
    fn tick<const CLOSED: bool>(&self, n: &mut u64, d: f64, hold: f64) -> [f64; 3] {
        self.0.tick::<CLOSED>(n, d, hold)
    }
}

#[test]
fn a_model_without_single_arm_doppler_is_handed_none() {
    let mut cfg = config(0.5);
    let (offset, amp, period) = (3.0e3, 2.0e3, 0.1);
    cfg.doppler = super::DopplerInput::Analytic {
        offset_hz: offset,
        amplitude_hz: amp,
        period_s: period,
        phase_rad: 0.0,
    };
    let fs = cfg.sample_rate_hz;
    let run = |with: bool| {
        let mut sink = super::sink::VecSink::<3>::default();
        let tones = Tones { fs };
        let r = if with {
            drive(&tones, &cfg, 1, &mut sink, Control::default())
        } else {
            drive(&OwnDoppler(tones), &cfg, 1, &mut sink, Control::default())
        };
        assert_eq!(r.unwrap(), Outcome::Completed);
        sink.frames
    };
    let (read, skipped) = (run(true), run(false));
    assert_eq!(read.len() as u64, cfg.samples());
    // The Doppler channel: the analytic input (the rotating phasor stays within 1e-6 Hz of
    // the sine over a block), or exactly zero for a model that reads its own.
    for (n, (a, b)) in read.iter().zip(&skipped).enumerate() {
        let want = offset + amp * (2.0 * PI * n as f64 / fs / period).sin();
        assert!((a[2] - want).abs() < 1e-6, "{n}: {} vs {want}", a[2]);
        assert_eq!(b[2], 0.0, "{n}");
        assert_eq!((a[0], a[1]), (b[0], b[1]), "{n}");
    }
}
