//! A parameter sweep: a design, the axes of a [`Grid`], the [`Metrics`] of every point (in
//! parallel), optionally time-domain metrics; results as CSV and JSON, shards and their merge.
//!
//! Files of a sweep folder:
//! - `sweep.csv`: one row per point (`index, status, <keys>, <metrics>, message`), numbers
//!   in Rust's shortest round-trip form, so a merge re-reads them exactly;
//! - `sweep.json`: the same rows as objects, with the varied keys and the design;
//! - `manifest.json`: the design text, its overrides, the axes, the shard, the command line
//!   and the timings (the only file whose bytes depend on how the sweep was run).
//!
//! `sweep.csv` and `sweep.json` of a merge of shards are byte-identical to those of the same
//! sweep run in one process: each point's evaluation depends only on the point.

use super::grid::Grid;
use super::metrics::{design_metrics, MetricSettings, Metrics, Status};
use super::time::{time_metrics, TimeMetrics, TimeSettings};
use crate::design::{Design, Override};
use crate::run::DesignSource;
use crate::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Which points of a grid a process computes: every `count`-th, starting at `index`
/// (0-based; the command line writes `--shard I/N` with `I` in `0..N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard (0-based).
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` (`0 <= I < N`).
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = || {
            Error::input(
                format!("--shard {s}"),
                "expected I/N with 0 <= I < N, e.g. `0/4`",
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The point indices of this shard among `len`.
    pub fn points(&self, len: usize) -> Vec<usize> {
        (self.index..len).step_by(self.count).collect()
    }
}

/// What a sweep is asked to do.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    /// The design.
    pub design: DesignSource,
    /// `--set` overrides applied before the varied keys.
    pub overrides: Vec<Override>,
    /// The points.
    pub grid: Grid,
    /// The frequency-domain metrics' settings.
    pub settings: MetricSettings,
    /// Time-domain metrics too, if given.
    pub time: Option<TimeSettings>,
    /// Only this shard's points (`None`: all).
    pub shard: Option<Shard>,
}

/// One point's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The point's index in the grid.
    pub index: usize,
    /// The varied keys' values, in axis order.
    pub values: Vec<f64>,
    /// The frequency-domain metrics (with the point's status).
    pub metrics: Metrics,
    /// The time-domain metrics, when asked for.
    pub time: Option<TimeMetrics>,
}

/// What `sweep.json` holds (and a merge checks to be equal across shards).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepHeader {
    /// The design's name.
    pub design: String,
    /// Its TOML text after the `--set` overrides.
    pub design_toml: String,
    /// Those overrides.
    pub overrides: Vec<Override>,
    /// The axes.
    pub grid: Grid,
    /// The suppression band (Hz).
    pub band: (f64, f64),
    /// Whether the pulling was computed, and on which day.
    pub pulling_source: Option<String>,
    /// The time-domain settings, if any.
    pub time: Option<TimeSettings>,
}

/// A sweep's (or a shard's) result.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// What was swept.
    pub header: SweepHeader,
    /// The rows, by increasing index.
    pub rows: Vec<Row>,
    /// The shard, if one.
    pub shard: Option<Shard>,
    /// Wall-clock time (s).
    pub wall_s: f64,
}

/// Runs a sweep (or one shard of it) in parallel over rayon's pool. `progress` gets the
/// number of points done (from any thread). A failing point is a row, never an error; the
/// errors are a design that does not load or a base override that does not validate.
pub fn sweep(req: &SweepRequest, progress: &(dyn Fn(u64) + Sync)) -> Result<SweepResult> {
    let t0 = Instant::now();
    let (base, _) = crate::run::resolve_design(&req.design, &req.overrides)?;
    check_keys(&base, &req.grid)?;
    let indices = match req.shard {
        Some(s) => s.points(req.grid.len()),
        None => (0..req.grid.len()).collect(),
    };
    let done = AtomicU64::new(0);
    let rows: Vec<Row> = indices
        .par_iter()
        .map(|&i| {
            let row = point(&base, req, i);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            row
        })
        .collect();
    Ok(SweepResult {
        header: SweepHeader {
            design: base.name.clone(),
            design_toml: base.source_text.clone(),
            overrides: base.overrides.clone(),
            grid: req.grid.clone(),
            band: req.settings.band,
            pulling_source: req.settings.pulling.as_ref().map(|p| p.source.clone()),
            time: req.time.clone(),
        },
        rows,
        shard: req.shard,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// Every varied key set alone to its axis's first value: a key the design cannot take (no
/// such stage, unknown key, wrong type) is the sweep's error; a value out of range is only
/// that row's problem.
fn check_keys(base: &Design, grid: &Grid) -> Result<()> {
    for a in &grid.axes {
        let v = super::grid::format_value(a.lo);
        if let Err(e) = base.with_overrides(&[(a.key.clone(), v)]) {
            let msg = e.to_string();
            let structural = [
                "no stage",
                "unknown field",
                "invalid type",
                "not a table",
                "not an array",
                "out of range",
                "takes only",
                "takes no",
            ];
            if structural.iter().any(|s| msg.contains(s)) {
                return Err(Error::input(format!("--vary {}", a.key), msg));
            }
        }
    }
    Ok(())
}

/// One point: the design with the point's values, its metrics, its time metrics.
fn point(base: &Design, req: &SweepRequest, i: usize) -> Row {
    let values = req.grid.point(i);
    let d = match base.with_overrides(&req.grid.overrides(i)) {
        Ok(d) => d,
        Err(e) => {
            return Row {
                index: i,
                values,
                metrics: Metrics::failed(Status::Invalid, e.to_string()),
                time: req.time.as_ref().map(|_| TimeMetrics::none()),
            }
        }
    };
    let mut metrics = design_metrics(&d, &req.settings);
    let time = req.time.as_ref().map(|t| {
        let tm = time_metrics(&d, t);
        if metrics.status == Status::Ok {
            if let Some(msg) = &tm.failure {
                metrics.status = if tm.diverged {
                    Status::Diverged
                } else {
                    Status::Failed
                };
                metrics.message = msg.clone();
            }
        }
        tm
    });
    Row {
        index: i,
        values,
        metrics,
        time,
    }
}

/// A number as written in `sweep.csv`: shortest round-trip form, empty for none.
fn num(x: Option<f64>) -> String {
    match x {
        Some(v) => format!("{v}"),
        None => String::new(),
    }
}

impl SweepResult {
    /// The CSV header line's fields.
    pub fn columns(&self) -> Vec<String> {
        let mut c = vec!["index".to_string(), "status".to_string()];
        c.extend(self.header.grid.axes.iter().map(|a| a.key.clone()));
        c.extend(Metrics::NAMES.iter().map(|s| s.to_string()));
        if self.header.time.is_some() {
            c.extend(TimeMetrics::NAMES.iter().map(|s| s.to_string()));
        }
        c.push("message".to_string());
        c
    }

    /// `sweep.csv`'s text.
    pub fn csv(&self) -> Result<String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let err = |e: csv::Error| Error::failed(format!("writing sweep.csv: {e}"));
        w.write_record(self.columns()).map_err(err)?;
        for r in &self.rows {
            let mut rec = vec![r.index.to_string(), r.metrics.status.as_str().to_string()];
            rec.extend(r.values.iter().map(|&v| num(Some(v))));
            rec.extend(r.metrics.values().iter().map(|&v| num(v)));
            if self.header.time.is_some() {
                let t = r.time.clone().unwrap_or_else(TimeMetrics::none);
                rec.extend(t.values().iter().map(|&v| num(v)));
            }
            rec.push(r.metrics.message.clone());
            w.write_record(&rec).map_err(err)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| Error::failed(format!("writing sweep.csv: {e}")))?;
        String::from_utf8(bytes).map_err(|e| Error::failed(format!("sweep.csv: {e}")))
    }

    /// `sweep.json`'s text (no timings).
    pub fn json(&self) -> Result<String> {
        #[derive(Serialize)]
        struct J<'a> {
            format: &'static str,
            armlock_version: &'static str,
            #[serde(flatten)]
            header: &'a SweepHeader,
            columns: Vec<String>,
            rows: &'a [Row],
        }
        let j = J {
            format: "armlock-sweep-1",
            armlock_version: env!("CARGO_PKG_VERSION"),
            header: &self.header,
            columns: self.columns(),
            rows: &self.rows,
        };
        serde_json::to_string_pretty(&j)
            .map(|s| s + "\n")
            .map_err(|e| Error::failed(format!("serialising sweep.json: {e}")))
    }

    /// Writes `sweep.csv`, `sweep.json` and `manifest.json` into `out`; returns the files.
    pub fn write(&self, out: &Path, command_line: &[String]) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let mut files = Vec::new();
        let mut put = |name: &str, text: &str| -> Result<()> {
            let p = out.join(name);
            std::fs::write(&p, text).map_err(|e| Error::io(&p, e))?;
            files.push(p);
            Ok(())
        };
        put("sweep.csv", &self.csv()?)?;
        put("sweep.json", &self.json()?)?;
        let counts = self.status_counts();
        let manifest = serde_json::json!({
            "format": "armlock-sweep-manifest-1",
            "armlock_version": env!("CARGO_PKG_VERSION"),
            "command_line": command_line,
            "design": self.header.design,
            "design_toml": self.header.design_toml,
            "overrides": self.header.overrides,
            "varied": self.header.grid.axes,
            "points_total": self.header.grid.len(),
            "points_here": self.rows.len(),
            "shard": self.shard,
            "status_counts": counts,
            "wall_time_s": self.wall_s,
            "points_per_second": self.rows.len() as f64 / self.wall_s.max(1e-9),
            "threads": rayon::current_num_threads(),
        });
        let text = serde_json::to_string_pretty(&manifest)
            .map_err(|e| Error::failed(format!("manifest: {e}")))?;
        put("manifest.json", &(text + "\n"))?;
        Ok(files)
    }

    /// How many rows of each status, in a fixed order.
    pub fn status_counts(&self) -> Vec<(String, usize)> {
        let all = [
            Status::Ok,
            Status::Unstable,
            Status::Undecided,
            Status::Invalid,
            Status::Diverged,
            Status::Failed,
        ];
        all.iter()
            .map(|s| {
                (
                    s.as_str().to_string(),
                    self.rows.iter().filter(|r| r.metrics.status == *s).count(),
                )
            })
            .filter(|(_, n)| *n > 0)
            .collect()
    }

    /// A short account for the terminal.
    pub fn summary_text(&self) -> String {
        let mut s = String::new();
        let n = self.rows.len();
        let _ = write!(
            s,
            "{n} points of {} in {:.2} s ({:.0} points/s)",
            self.header.grid.len(),
            self.wall_s,
            n as f64 / self.wall_s.max(1e-9)
        );
        let c: Vec<String> = self
            .status_counts()
            .iter()
            .map(|(k, v)| format!("{v} {k}"))
            .collect();
        let _ = write!(s, ": {}", c.join(", "));
        s
    }
}

/// Reads a sweep folder back (its `sweep.json` header and `sweep.csv` rows: the CSV holds
/// the numbers in round-trip form, JSON floats may not parse back to the same bits).
pub fn read_sweep(dir: &Path) -> Result<SweepResult> {
    let jp = dir.join("sweep.json");
    let text = std::fs::read_to_string(&jp).map_err(|e| Error::io(&jp, e))?;
    #[derive(Deserialize)]
    struct J {
        format: String,
        #[serde(flatten)]
        header: SweepHeader,
    }
    let j: J = serde_json::from_str(&text).map_err(|e| {
        Error::input(
            format!("{}:{}", jp.display(), e.line()),
            format!("not a sweep.json: {e}"),
        )
    })?;
    if j.format != "armlock-sweep-1" {
        return Err(Error::input(
            jp.display().to_string(),
            format!("format `{}`, expected `armlock-sweep-1`", j.format),
        ));
    }
    let cp = dir.join("sweep.csv");
    let mut r = csv::Reader::from_path(&cp)
        .map_err(|e| Error::input(cp.display().to_string(), e.to_string()))?;
    let header = j.header;
    let nk = header.grid.axes.len();
    let with_time = header.time.is_some();
    let mut rows = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let at = format!("{}:{}", cp.display(), line + 2);
        let rec = rec.map_err(|e| Error::input(at.clone(), e.to_string()))?;
        let f = |i: usize| -> Result<Option<f64>> {
            let s = rec.get(i).unwrap_or("");
            if s.is_empty() {
                return Ok(None);
            }
            s.parse::<f64>().map(Some).map_err(|_| {
                Error::input(
                    at.clone(),
                    format!("column {}: `{s}` is not a number", i + 1),
                )
            })
        };
        let index: usize = rec
            .get(0)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| Error::input(at.clone(), "column 1: expected the point index"))?;
        let status: Status = serde_json::from_value(serde_json::Value::String(
            rec.get(1).unwrap_or("").to_string(),
        ))
        .map_err(|_| Error::input(at.clone(), "column 2: unknown status"))?;
        let mut values = Vec::with_capacity(nk);
        for k in 0..nk {
            values.push(f(2 + k)?.unwrap_or(f64::NAN));
        }
        let base = 2 + nk;
        let mut m = [None; 15];
        for (k, slot) in m.iter_mut().enumerate() {
            *slot = f(base + k)?;
        }
        let mut next = base + 15;
        let time = if with_time {
            let mut t = [None; TimeMetrics::COUNT];
            for (k, slot) in t.iter_mut().enumerate() {
                *slot = f(next + k)?;
            }
            next += TimeMetrics::COUNT;
            Some(TimeMetrics::from_values(&t))
        } else {
            None
        };
        let message = rec.get(next).unwrap_or("").to_string();
        let mut metrics = Metrics::from_values(&m);
        metrics.status = status;
        metrics.message = message;
        rows.push(Row {
            index,
            values,
            metrics,
            time,
        });
    }
    Ok(SweepResult {
        header,
        rows,
        shard: None,
        wall_s: 0.0,
    })
}

/// Merges shard folders into one result: the same header in each, every point exactly once.
pub fn merge(dirs: &[PathBuf]) -> Result<SweepResult> {
    let t0 = Instant::now();
    let mut parts = Vec::new();
    for d in dirs {
        parts.push((d, read_sweep(d)?));
    }
    let Some((d0, first)) = parts.first() else {
        return Err(Error::input("sweep merge", "no shard folders given"));
    };
    let header = first.header.clone();
    for (d, p) in &parts[1..] {
        if p.header != header {
            return Err(Error::input(
                d.display().to_string(),
                format!(
                    "not a shard of the same sweep as {} (design, overrides, axes or settings differ)",
                    d0.display()
                ),
            ));
        }
    }
    let n = header.grid.len();
    let mut slots: Vec<Option<Row>> = vec![None; n];
    for (d, p) in parts {
        for r in p.rows {
            if r.index >= n {
                return Err(Error::input(
                    d.display().to_string(),
                    format!("point {} outside the grid of {n} points", r.index),
                ));
            }
            if slots[r.index].is_some() {
                return Err(Error::input(
                    d.display().to_string(),
                    format!("point {} is in more than one shard", r.index),
                ));
            }
            let i = r.index;
            slots[i] = Some(r);
        }
    }
    let missing: Vec<usize> = (0..n).filter(|&i| slots[i].is_none()).collect();
    if !missing.is_empty() {
        let first: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
        return Err(Error::input(
            "sweep merge",
            format!(
                "{} of {n} points missing (e.g. {}): a shard is missing or incomplete",
                missing.len(),
                first.join(", ")
            ),
        ));
    }
    Ok(SweepResult {
        header,
        rows: slots.into_iter().flatten().collect(),
        shard: None,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
