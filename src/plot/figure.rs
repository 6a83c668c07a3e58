//! A figure: panels on a grid, and its outputs (SVG, PNG, geometry).

use std::path::{Path, PathBuf};

use super::check::{self, PanelGeometry, Problem};
use super::frame::Frame;
use super::{layout, render, shapes, text, Panel};
use crate::{Error, Result};

/// Where a panel sits on a grid: top-left cell and span (in cells).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cell {
    pub row: usize,
    pub col: usize,
    pub rows: usize,
    pub cols: usize,
}

/// A figure: title, pixel size, panels and their layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub title: String,
    pub width: u32,
    pub height: u32,
    /// `None` = vertical stack (one column, one row per panel); `Some((rows, cols))` = grid.
    pub grid: Option<(usize, usize)>,
    /// Relative row heights (missing rows weigh 1).
    pub row_heights: Vec<f64>,
    /// Panels with an explicit cell, or `None` = next free cell in row-major order.
    pub panels: Vec<(Panel, Option<Cell>)>,
    /// All panels without an explicit x range get the automatic x range of all of them
    /// together (per scale): stacked time series or Bode panels with one time/frequency axis.
    pub share_x: bool,
}

impl Figure {
    /// An empty 900x600 figure stacking panels vertically.
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            width: 900,
            height: 600,
            grid: None,
            row_heights: Vec::new(),
            panels: Vec::new(),
            share_x: false,
        }
    }
    /// Size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }
    /// Lay the panels out on a `rows x cols` grid instead of a vertical stack.
    pub fn grid(mut self, rows: usize, cols: usize) -> Self {
        self.grid = Some((rows, cols));
        self
    }
    /// Relative row heights, e.g. `[3.0, 1.0]` for a main panel over a small residual panel.
    pub fn heights(mut self, weights: &[f64]) -> Self {
        self.row_heights = weights.to_vec();
        self
    }
    /// Give all panels without an explicit x range one common automatic x range.
    pub fn share_x(mut self) -> Self {
        self.share_x = true;
        self
    }
    /// Append a panel (next free cell).
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push((p, None));
        self
    }
    /// Place a panel at grid cell `(row, col)` spanning `rows x cols` cells.
    pub fn panel_at(mut self, p: Panel, row: usize, col: usize, rows: usize, cols: usize) -> Self {
        self.panels.push((
            p,
            Some(Cell {
                row,
                col,
                rows,
                cols,
            }),
        ));
        self
    }

    /// The resolved axes of every panel (pixel rectangle of the plot area, data ranges,
    /// ticks), in panel order. Errors as for rendering.
    pub fn frames(&self) -> Result<Vec<Frame>> {
        text::ensure_font()?;
        layout::frames(self)
    }

    /// The resolved geometry of every panel: its frame and what it draws in pixels (the
    /// input of [`check`](super::check)).
    pub fn geometry(&self) -> Result<Vec<PanelGeometry>> {
        Ok(self
            .frames()?
            .into_iter()
            .zip(&self.panels)
            .map(|(frame, (p, _))| PanelGeometry {
                drawn: shapes::drawn(p, &frame),
                frame,
            })
            .collect())
    }

    /// The figure's problems (a legend over data, an axis with fewer than three labelled
    /// ticks); empty when it passes.
    pub fn check(&self) -> Result<Vec<Problem>> {
        Ok(check::check(&self.geometry()?))
    }

    /// Render to an SVG document.
    pub fn to_svg_string(&self) -> Result<String> {
        render::svg_string(self)
    }

    /// Render to PNG bytes (RGB, `width x height`).
    pub fn to_png_bytes(&self) -> Result<Vec<u8>> {
        render::png_bytes(self)
    }

    /// Write an SVG file.
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let s = self.to_svg_string()?;
        crate::io::write_bytes_atomic(path, s)
    }

    /// Write a PNG file.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let b = self.to_png_bytes()?;
        crate::io::write_bytes_atomic(path, b)
    }

    /// Write `dir/stem.svg` and `dir/stem.png` (creating `dir`), returning both paths.
    /// With [`STRICT_ENV`] set, a figure that fails [`Figure::check`] is an error instead.
    pub fn save(&self, dir: impl AsRef<Path>, stem: &str) -> Result<Vec<PathBuf>> {
        if strict() {
            self.save_checked(dir, stem)
        } else {
            self.save_unchecked(dir.as_ref(), stem)
        }
    }

    /// [`Figure::save`] that first runs [`Figure::check`] and refuses a figure with a
    /// legend over data or an axis with fewer than three labelled ticks.
    pub fn save_checked(&self, dir: impl AsRef<Path>, stem: &str) -> Result<Vec<PathBuf>> {
        let dir = dir.as_ref();
        let problems = self.check()?;
        if !problems.is_empty() {
            let list: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
            return Err(Error::failed(format!(
                "figure {}: {}",
                dir.join(format!("{stem}.svg")).display(),
                list.join("; ")
            )));
        }
        self.save_unchecked(dir, stem)
    }

    fn save_unchecked(&self, dir: &Path, stem: &str) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let svg = dir.join(format!("{stem}.svg"));
        let png = dir.join(format!("{stem}.png"));
        self.write_svg(&svg)?;
        self.write_png(&png)?;
        Ok(vec![svg, png])
    }
}

/// Environment variable that makes [`Figure::save`] (and the report's figures) refuse a
/// figure failing [`Figure::check`]: the tests run every command with it set.
pub const STRICT_ENV: &str = "ARMLOCK_STRICT_FIGURES";

/// Whether [`STRICT_ENV`] is set (to anything but empty or `0`).
pub fn strict() -> bool {
    std::env::var_os(STRICT_ENV).is_some_and(|v| !v.is_empty() && v != "0")
}
