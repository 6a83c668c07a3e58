//! Designs side by side: one [`Metrics`] row per design with the differences to the first
//! (markdown, CSV, JSON) and overlay figures (Bode, Nyquist, noise budget) drawn with the
//! plot library as is.

use crate::design::Design;
use crate::plot::{Axis, Color, Figure, Legend, Panel, Series, Style};
use crate::response::grid::logspace;
use crate::response::{db, noise_budget};
use crate::study::metrics::{metrics, MetricSettings, Metrics};
use crate::system::System;
use crate::Result;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

const PALETTE: [Color; 6] = [
    Color::BLUE,
    Color::VERMILLION,
    Color::GREEN,
    Color::ORANGE,
    Color::PURPLE,
    Color::GREY,
];

/// The compared designs and their metrics.
pub struct Comparison {
    /// Design names, in the order given.
    pub names: Vec<String>,
    /// Their systems.
    pub systems: Vec<System>,
    /// Their metrics.
    pub metrics: Vec<Metrics>,
}

/// Builds the comparison (errors name the design that does not build).
pub fn compare(designs: &[Design], s: &MetricSettings) -> Result<Comparison> {
    let systems = designs
        .iter()
        .map(System::from_design)
        .collect::<Result<Vec<_>>>()?;
    let metrics = systems.iter().map(|sys| metrics(sys, s)).collect();
    Ok(Comparison {
        names: designs.iter().map(|d| d.name.clone()).collect(),
        systems,
        metrics,
    })
}

fn fmt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |v| format!("{v:.6}"))
}

impl Comparison {
    /// JSON: per design its metrics and the differences to the first.
    pub fn to_json(&self) -> Value {
        let first = self.metrics[0].values();
        let rows: Vec<Value> = self
            .names
            .iter()
            .zip(&self.metrics)
            .map(|(n, m)| {
                let diff: serde_json::Map<String, Value> = Metrics::NAMES
                    .iter()
                    .zip(m.values().iter().zip(&first))
                    .map(|(k, (a, b))| {
                        let d = match (a, b) {
                            (Some(a), Some(b)) => json!(a - b),
                            _ => Value::Null,
                        };
                        (k.to_string(), d)
                    })
                    .collect();
                json!({"design": n, "status": m.status.as_str(), "metrics": m, "minus_first": diff})
            })
            .collect();
        json!({"designs": rows, "reference": self.names[0]})
    }

    /// CSV: one row per design, each metric then its difference to the first.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("design,status");
        for k in Metrics::NAMES {
            out.push_str(&format!(",{k},{k}_minus_first"));
        }
        out.push('\n');
        let first = self.metrics[0].values();
        for (n, m) in self.names.iter().zip(&self.metrics) {
            out.push_str(&format!("{n},{}", m.status.as_str()));
            for (a, b) in m.values().iter().zip(&first) {
                let d = a.zip(*b).map(|(a, b)| a - b);
                out.push_str(&format!(
                    ",{},{}",
                    a.map_or(String::new(), |v| v.to_string()),
                    d.map_or(String::new(), |v| v.to_string())
                ));
            }
            out.push('\n');
        }
        out
    }

    /// Markdown: metrics as rows, designs as columns (the others with `(diff)`).
    pub fn to_markdown(&self) -> String {
        let mut out = format!("| metric | {} |\n|---|", self.names.join(" | "));
        out.push_str(&"---|".repeat(self.names.len()));
        out.push('\n');
        let first = self.metrics[0].values();
        for (i, k) in Metrics::NAMES.iter().enumerate() {
            out.push_str(&format!("| {k} |"));
            for (j, m) in self.metrics.iter().enumerate() {
                let v = m.values()[i];
                let cell = match (j, v, first[i]) {
                    (0, _, _) | (_, None, _) | (_, _, None) => fmt(v),
                    (_, Some(a), Some(b)) => format!("{} ({:+.4})", fmt(Some(a)), a - b),
                };
                out.push_str(&format!(" {cell} |"));
            }
            out.push('\n');
        }
        out
    }

    /// Bode overlay: `|L|` and `|1/(1+L)|` of every design.
    pub fn bode(&self) -> Figure {
        let f = logspace(1e-4, 1e5, 200);
        let mut mag = Panel::new(
            Axis::log("Frequency [Hz]"),
            Axis::linear("Magnitude [dB]").range(-120.0, 80.0),
        )
        .hline(0.0, Style::new().dashed().color(Color::GREY), "")
        .legend(Legend::TopRight);
        let mut ph = Panel::new(
            Axis::log("Frequency [Hz]"),
            Axis::linear("arg L [deg]").range(-180.0, 180.0),
        )
        .legend(Legend::Hidden);
        for (i, (n, s)) in self.names.iter().zip(&self.systems).enumerate() {
            let lp = s.delayed_loop();
            let c = PALETTE[i % PALETTE.len()];
            let pts = lp.bode(&f);
            let l: Vec<f64> = pts.iter().map(|p| db(p.l.norm())).collect();
            let cl: Vec<f64> = pts.iter().map(|p| db(p.closed.norm())).collect();
            let a: Vec<f64> = pts.iter().map(|p| p.l.arg().to_degrees()).collect();
            mag = mag
                .series(Series::line(format!("{n}: L"), &f, &l).color(c))
                .series(
                    Series::line(format!("{n}: 1/(1+L)"), &f, &cl)
                        .color(c)
                        .dashed(),
                );
            ph = ph.series(Series::points(format!("{n}: arg L"), &f, &a).color(c));
        }
        Figure::new(format!("Bode: {}", self.names.join(" vs ")))
            .size(1000, 750)
            .heights(&[1.4, 1.0])
            .panel(mag)
            .panel(ph)
    }

    /// Nyquist overlay near -1 (the region the margins live in).
    pub fn nyquist(&self) -> Figure {
        let f = logspace(1e-4, 1e5, 600);
        let mut p = Panel::new(
            Axis::linear("Re L").range(-3.0, 2.0),
            Axis::linear("Im L").range(-2.5, 2.5),
        )
        .legend(Legend::TopRight);
        for (i, (n, s)) in self.names.iter().zip(&self.systems).enumerate() {
            let lp = s.delayed_loop();
            let (re, im): (Vec<f64>, Vec<f64>) = f
                .iter()
                .map(|&x| lp.open_loop(x))
                .filter(|z| z.norm() < 5.0)
                .map(|z| (z.re, z.im))
                .unzip();
            p = p.series(Series::points(n.clone(), &re, &im).color(PALETTE[i % PALETTE.len()]));
        }
        let t: Vec<f64> = (0..=200)
            .map(|k| k as f64 * std::f64::consts::TAU / 200.0)
            .collect();
        let cx: Vec<f64> = t.iter().map(|a| -1.0 + a.cos()).collect();
        let cy: Vec<f64> = t.iter().map(|a| a.sin()).collect();
        p = p.series(
            Series::line("|1+L| = 1", &cx, &cy)
                .color(Color::GREY)
                .dashed(),
        );
        Figure::new(format!("Nyquist: {}", self.names.join(" vs ")))
            .size(900, 900)
            .panel(p)
    }

    /// Noise-budget overlay: the total locked noise of every design and the free laser.
    pub fn budget(&self) -> Figure {
        let f = logspace(1e-3, 1e4, 100);
        let mut p = Panel::new(Axis::log("Frequency [Hz]"), Axis::log("ASD [Hz/sqrt(Hz)]"))
            .legend(Legend::TopRight);
        for (i, (n, s)) in self.names.iter().zip(&self.systems).enumerate() {
            let b = noise_budget(&s.delayed_loop(), &s.budget_inputs(), &f);
            if i == 0 {
                p = p.series(
                    Series::line("free-running laser", &f, b.curve("free_running"))
                        .color(Color::GREY),
                );
            }
            p = p.series(
                Series::line(format!("{n}: total"), &f, &b.total).color(PALETTE[i % PALETTE.len()]),
            );
        }
        Figure::new(format!("Noise budget: {}", self.names.join(" vs ")))
            .size(1000, 650)
            .panel(p)
    }

    /// Writes compare.md/.csv/.json and the three figures into `out`.
    pub fn save(&self, out: &Path, figures: bool) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(out).map_err(|e| crate::Error::io(out, e))?;
        let mut files = Vec::new();
        for (name, text) in [
            (
                "compare.md",
                format!(
                    "# Comparing designs\n\nDifferences in parentheses are to `{}`.\n\n{}",
                    self.names[0],
                    self.to_markdown()
                ),
            ),
            ("compare.csv", self.to_csv()),
            (
                "compare.json",
                serde_json::to_string_pretty(&self.to_json()).unwrap_or_default(),
            ),
        ] {
            let p = out.join(name);
            std::fs::write(&p, text).map_err(|e| crate::Error::io(&p, e))?;
            files.push(p);
        }
        if figures {
            files.extend(self.bode().save(out, "compare-bode")?);
            files.extend(self.nyquist().save(out, "compare-nyquist")?);
            files.extend(self.budget().save(out, "compare-budget")?);
        }
        Ok(files)
    }
}
