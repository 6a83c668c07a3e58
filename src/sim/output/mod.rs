//! Simulation output: streaming decimation, `.npz`/CSV writers, manifests, ensembles.
//!
//! [`RunWriter`] is a [`FrameSink`]: a model pushes one [`Frame`] per simulation sample and
//! the writer either keeps every sample ([`FullRate`]) or passes the frames through an
//! anti-alias decimator (any [`Downsample`]), then appends the time stamp `t` and the
//! channels (any width `N`, named by the model's [`ChannelSet`]; by default the eight of
//! [`CHANNELS`]) to one raw `.npy` column file each, in large blocks (no I/O per sample; memory
//! is bounded whatever the duration). [`RunWriter::finish`] packs the columns into
//! `run.npz` (numpy: `np.load('run.npz')['master']`) and writes the final `manifest.json`.
//!
//! Layout of a run directory:
//! - `run.npz`: arrays `t` (s) and each of [`CHANNELS`] (Hz), all the same length;
//! - `run.csv` (optional): `t` then one column per channel, a header with units;
//! - `manifest.json`: see [`Manifest`]; `completed` and `status` say whether it is partial;
//! - `parts/` (only while running, or after a hard kill): the columns as `.npy` files,
//!   valid up to the last checkpoint.
//!
//! ```
//! use armlock::sim::output::{FullRate, RunInfo, RunWriter, WriterOptions};
//! use armlock::sim::sink::{FrameSink, Outcome};
//! # fn main() -> armlock::Result<()> {
//! let dir = tempfile::tempdir().unwrap();
//! let info = RunInfo { model: "demo".into(), sample_rate_hz: 100.0, duration_requested_s: 1.0,
//!                      ..Default::default() };
//! let mut w = RunWriter::create(dir.path(), info, FullRate, WriterOptions::default())?;
//! for n in 0..100 {
//!     w.push(&[n as f64; 8])?;
//! }
//! let manifest = w.finish(&Ok(Outcome::Completed))?;
//! assert!(manifest.completed);
//! assert_eq!(manifest.samples_saved, 100);
//! # Ok(()) }
//! ```

mod downsample;
mod ensemble;
mod guard;
mod manifest;
mod npy;
mod read;

pub use downsample::{Decimate, Downsample, FullRate, Saver};
pub use ensemble::{parse_seeds, run_ensemble, seed_dir, EnsembleEntry, EnsembleManifest};
pub use guard::{clear_previous, previous_run_files, DirLock, LOCK_FILE};
pub use manifest::{
    write_json_atomic, ChannelInfo, DesignInfo, DopplerInfo, Manifest, MasterStats, RunInfo,
};
pub use npy::{header as npy_header, pack_npz, HEADER_LEN as NPY_HEADER_LEN};
pub use read::{read_npy, read_npy_bytes, read_npy_from, Npz, RunData};

use super::sink::{grace_channels, ChannelSet, Frame, FrameSink, Outcome, NCHAN};
use crate::{Error, Result};
use npy::Column;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Unit of each channel in [`CHANNELS`] order: every saved quantity is a frequency.
pub const UNITS: [&str; NCHAN] = ["Hz"; NCHAN];

/// Samples of each column buffered before a write (64 KiB per column).
pub const BLOCK: usize = 8192;

/// Input samples between looks at the wall clock (for checkpoints); a power of two.
const TICK: u64 = 1 << 18;

/// Options of a [`RunWriter`].
#[derive(Debug, Clone, Copy)]
pub struct WriterOptions {
    /// Also write `run.csv`.
    pub csv: bool,
    /// Wall time between checkpoints (columns flushed and made valid, manifest rewritten).
    pub checkpoint_every: Duration,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            csv: false,
            checkpoint_every: Duration::from_secs(2),
        }
    }
}

/// Running statistics of the saved master frequency (Welford: stable over 1e9 samples).
#[derive(Debug, Clone, Copy)]
struct Stats {
    n: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl Stats {
    fn new() -> Self {
        Stats {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
    #[inline(always)]
    fn add(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }
    fn get(&self) -> MasterStats {
        if self.n == 0 {
            return MasterStats::default();
        }
        let var = self.m2 / self.n as f64;
        MasterStats {
            peak_to_peak_hz: self.max - self.min,
            rms_hz: (var + self.mean * self.mean).sqrt(),
            mean_hz: self.mean,
            min_hz: self.min,
            max_hz: self.max,
        }
    }
}

/// Everything of the writer except the decimator (split so the decimator's output can be
/// borrowed while the columns are written).
struct Outputs<const N: usize> {
    dir: PathBuf,
    parts_dir: PathBuf,
    cols: Vec<Column>,
    csv: Option<(PathBuf, csv::Writer<BufWriter<File>>)>,
    fs_in: f64,
    delay_s: f64,
    n_in: u64,
    n_out: u64,
    in_block: usize,
    stats: Stats,
    /// The channel the statistics follow.
    stats_ch: usize,
    /// The frame indices of the saved channels, in column order.
    keep: Vec<usize>,
    /// A CSV row (`t` then the channels), allocated once.
    row: Vec<f64>,
    manifest: Manifest,
    started: Instant,
    last_checkpoint: Instant,
    every: Duration,
}

/// Streams a run to a directory: a [`FrameSink`] with bounded memory. See the module docs.
pub struct RunWriter<D = FullRate, const N: usize = NCHAN> {
    down: D,
    out: Outputs<N>,
}

impl<D: Downsample> RunWriter<D> {
    /// Creates (or reuses) `dir`, its column files and a `manifest.json` with status
    /// `running`, for the GRACE-FO models' 8 channels. `info.sample_rate_hz` is the rate
    /// frames will be pushed at.
    pub fn create(dir: &Path, info: RunInfo, down: D, opts: WriterOptions) -> Result<Self> {
        // Both GRACE-FO models' sets have the same names; statistics of the master laser.
        const GRACE: ChannelSet<NCHAN> = grace_channels(&[0]);
        Self::create_for(dir, info, down, opts, &GRACE)
    }
}

impl<const N: usize, D: Downsample<N>> RunWriter<D, N> {
    /// [`RunWriter::create`] for a model with the channel set `channels`: one column per
    /// channel, named and with units as declared there; the manifest's statistics follow
    /// [`ChannelSet::stats_channel`].
    pub fn create_for(
        dir: &Path,
        info: RunInfo,
        down: D,
        opts: WriterOptions,
        channels: &ChannelSet<N>,
    ) -> Result<Self> {
        Self::create_without(dir, info, down, opts, channels, &[])
    }

    /// [`RunWriter::create_for`] leaving out the channels at the indices `absent` (those a
    /// model does not have, see [`crate::sim::ModelEntry::absent`]): no column for them in
    /// `run.npz`/`run.csv` and none in the manifest's `channels`.
    pub fn create_without(
        dir: &Path,
        info: RunInfo,
        down: D,
        opts: WriterOptions,
        channels: &ChannelSet<N>,
        absent: &[usize],
    ) -> Result<Self> {
        let fs_in = info.sample_rate_hz;
        if !(fs_in.is_finite() && fs_in > 0.0) {
            return Err(Error::input(
                "sample rate",
                format!("{fs_in} Hz: expected a positive finite rate"),
            ));
        }
        let parts_dir = dir.join("parts");
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        // Never write through a link (a planted `parts` or `run.npz` link would lead the
        // run's files elsewhere).
        for name in ["run.npz", "run.csv", "manifest.json"] {
            crate::io::refuse_symlink(&dir.join(name))?;
        }
        crate::io::create_dir(&parts_dir)?;
        for stale in ["run.npz", "run.csv"] {
            // A previous run's output in the same directory would contradict the manifest.
            let p = dir.join(stale);
            if p.exists() {
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        let keep: Vec<usize> = (0..N).filter(|i| !absent.contains(i)).collect();
        let names: Vec<&str> = std::iter::once("t")
            .chain(keep.iter().map(|&i| channels.names[i]))
            .collect();
        let units: Vec<&str> = std::iter::once("s")
            .chain(keep.iter().map(|&i| channels.units[i]))
            .collect();
        let cols = names
            .iter()
            .map(|n| Column::create(&parts_dir.join(format!("{n}.npy")), BLOCK))
            .collect::<Result<Vec<_>>>()?;
        let csv = if opts.csv {
            // Streamed to a temporary name, renamed by `finish`.
            let p = crate::io::tmp_path(&dir.join("run.csv"));
            let f = crate::io::create_new_file(&p)?;
            let mut w = csv::Writer::from_writer(BufWriter::with_capacity(1 << 16, f));
            let header: Vec<String> = names
                .iter()
                .zip(&units)
                .map(|(c, u)| format!("{c} [{u}]"))
                .collect();
            w.write_record(&header)
                .map_err(|e| Error::io(&p, std::io::Error::other(e)))?;
            Some((p, w))
        } else {
            None
        };
        let mut files = vec!["run.npz".to_string(), "manifest.json".to_string()];
        if opts.csv {
            files.push("run.csv".into());
        }
        let manifest = Manifest {
            armlock_version: crate::VERSION.to_string(),
            save_rate_hz: down.rate_out(fs_in),
            decimator_delay_s: down.delay_s(),
            channels: names
                .iter()
                .zip(&units)
                .map(|(n, u)| ChannelInfo {
                    name: n.to_string(),
                    unit: u.to_string(),
                })
                .collect(),
            files,
            status: "running".into(),
            info,
            ..Default::default()
        };
        let now = Instant::now();
        let out = Outputs {
            dir: dir.to_path_buf(),
            parts_dir,
            cols,
            csv,
            fs_in,
            delay_s: down.delay_s(),
            n_in: 0,
            n_out: 0,
            in_block: 0,
            stats: Stats::new(),
            stats_ch: channels.stats_channel(),
            row: vec![0.0; keep.len() + 1],
            keep,
            manifest,
            started: now,
            last_checkpoint: now,
            every: opts.checkpoint_every,
        };
        out.manifest.write_atomic(&out.dir.join("manifest.json"))?;
        Ok(RunWriter { down, out })
    }

    /// Frames pushed so far.
    pub fn samples_in(&self) -> u64 {
        self.out.n_in
    }

    /// Samples saved so far.
    pub fn samples_saved(&self) -> u64 {
        self.out.n_out
    }

    /// Total capacity of the writer's own buffers, bytes: fixed at creation (the test of
    /// bounded memory checks it does not grow).
    pub fn buffer_capacity(&self) -> usize {
        self.out.cols.iter().map(|c| c.buffer_capacity()).sum()
    }

    /// The run directory.
    pub fn dir(&self) -> &Path {
        &self.out.dir
    }

    /// Flushes everything, makes the column files valid and rewrites the manifest (status
    /// `running`). Called automatically every [`WriterOptions::checkpoint_every`].
    pub fn checkpoint(&mut self) -> Result<()> {
        self.out.checkpoint()
    }

    /// Ends the run: flushes, packs `run.npz`, removes `parts/`, and writes the final
    /// manifest with `completed` and `status` from `result` (what the model's run returned).
    /// Whatever was saved stays readable even if the run failed; the returned manifest says
    /// how it ended. An error here means the output itself could not be written.
    pub fn finish(self, result: &Result<Outcome>) -> Result<Manifest> {
        let RunWriter { mut down, mut out } = self;
        let mut err = None;
        if let Ok(Outcome::Diverged { at_s, .. }) = result {
            // The decimator still holds the last frames and its delay's worth of signal:
            // bring them out (holding the last frame), so the run keeps its last seconds.
            let pad = (out.delay_s * out.fs_in).ceil() as u64;
            let (n_in, at) = (out.n_in as i64, *at_s);
            let mut after = 0u64;
            down.flush(pad, &mut |off, y| {
                let n = (n_in + off).max(0) as u64;
                if n as f64 / out.fs_in - out.delay_s > at {
                    after += 1;
                }
                if let Err(e) = out.write(n, y) {
                    err.get_or_insert(e);
                }
            });
            out.manifest.samples_after_divergence = Some(after);
        }
        let flushed = match err.take() {
            Some(e) => Err(e),
            None => out.flush_all(),
        };
        let (completed, mut status) = status_of(result, out.manifest.info.guard_hz);
        if let Err(e) = flushed {
            status = format!("partial: failed: {e}");
            err = Some(e);
        }
        out.fill_manifest();
        let parts: Vec<PathBuf> = out.cols.iter().map(|c| c.path().to_path_buf()).collect();
        drop(std::mem::take(&mut out.cols));
        if let Some((tmp, w)) = out.csv.take() {
            let csv = out.dir.join("run.csv");
            let done = match (err.is_none(), w.into_inner()) {
                (true, Ok(f)) => {
                    drop(f);
                    std::fs::rename(&tmp, &csv).map_err(|e| Error::io(&csv, e))
                }
                (_, Err(e)) => Err(Error::io(&csv, e.into_error())),
                (false, Ok(_)) => Err(Error::failed("not written")),
            };
            if let Err(e) = done {
                let _ = std::fs::remove_file(&tmp);
                if err.is_none() {
                    status = format!("partial: failed: {e}");
                    err = Some(e);
                }
            }
        }
        let npz = out.dir.join("run.npz");
        match pack_npz(&npz, &parts) {
            Err(e) => {
                status = format!("partial: failed: packing run.npz: {e} (columns kept in parts/)");
                err.get_or_insert(e);
            }
            // The columns are now in run.npz; keeping them would double the disk use.
            Ok(()) => {
                let _ = std::fs::remove_dir_all(&out.parts_dir);
            }
        }
        out.manifest.completed = completed && err.is_none();
        out.manifest.status = status;
        let written = out.manifest.write_final(&out.dir.join("manifest.json"));
        match (err, written) {
            (Some(e), _) | (None, Err(e)) => Err(e),
            (None, Ok(())) => Ok(out.manifest),
        }
    }
}

/// `(completed, status)` of a run that returned `result` (see [`Manifest::status`]).
pub fn status_of(result: &Result<Outcome>, guard_hz: Option<f64>) -> (bool, String) {
    match result {
        Ok(Outcome::Completed) => (true, "complete".into()),
        Ok(Outcome::Interrupted { at_s }) => {
            (false, format!("partial: interrupted at t = {at_s} s"))
        }
        Ok(Outcome::Diverged { at_s, value_hz }) => (
            false,
            match guard_hz {
                Some(g) => format!(
                    "partial: diverged at t = {at_s} s (|master| = {:.6e} Hz > guard {g:.3e} Hz)",
                    value_hz.abs()
                ),
                None => format!(
                    "partial: diverged at t = {at_s} s (|master| = {:.6e} Hz)",
                    value_hz.abs()
                ),
            },
        ),
        Err(e) => (false, format!("partial: failed: {e}")),
    }
}

impl<const N: usize> Outputs<N> {
    #[inline(always)]
    fn write(&mut self, n: u64, y: &Frame<N>) -> Result<()> {
        let t = n as f64 / self.fs_in - self.delay_s;
        self.cols[0].push(t);
        for (c, &i) in self.cols[1..].iter_mut().zip(&self.keep) {
            c.push(y[i]);
        }
        self.stats.add(y[self.stats_ch]);
        if let Some((p, w)) = &mut self.csv {
            let row = &mut self.row;
            row[0] = t;
            for (r, &i) in row[1..].iter_mut().zip(&self.keep) {
                *r = y[i];
            }
            w.serialize(&row[..])
                .map_err(|e| Error::io(&*p, std::io::Error::other(e)))?;
        }
        self.n_out += 1;
        self.in_block += 1;
        if self.in_block == BLOCK {
            self.in_block = 0;
            for c in &mut self.cols {
                c.flush()?;
            }
        }
        Ok(())
    }

    fn tick(&mut self) -> Result<()> {
        if self.last_checkpoint.elapsed() >= self.every {
            self.checkpoint()?;
        }
        Ok(())
    }

    fn flush_all(&mut self) -> Result<()> {
        for c in &mut self.cols {
            c.checkpoint()?;
        }
        if let Some((p, w)) = &mut self.csv {
            w.flush().map_err(|e| Error::io(&*p, e))?;
        }
        Ok(())
    }

    fn fill_manifest(&mut self) {
        let wall = self.started.elapsed().as_secs_f64();
        let m = &mut self.manifest;
        m.samples_simulated = self.n_in;
        m.samples_saved = self.n_out;
        m.duration_simulated_s = self.n_in as f64 / self.fs_in;
        m.master = self.stats.get();
        m.wall_time_s = wall;
        m.samples_per_second = if wall > 0.0 {
            self.n_in as f64 / wall
        } else {
            0.0
        };
        m.speed_vs_real_time = if wall > 0.0 {
            m.duration_simulated_s / wall
        } else {
            0.0
        };
    }

    fn checkpoint(&mut self) -> Result<()> {
        self.flush_all()?;
        self.fill_manifest();
        self.manifest.status = "running".into();
        self.manifest
            .write_atomic(&self.dir.join("manifest.json"))?;
        self.last_checkpoint = Instant::now();
        Ok(())
    }
}

impl<const N: usize, D: Downsample<N>> FrameSink<N> for RunWriter<D, N> {
    #[inline(always)]
    fn push(&mut self, frame: &Frame<N>) -> Result<()> {
        let n = self.out.n_in;
        self.out.n_in = n + 1;
        if let Some(y) = self.down.push(frame) {
            self.out.write(n, y)?;
        }
        if self.out.n_in & (TICK - 1) == 0 {
            self.out.tick()?;
        }
        Ok(())
    }
}
