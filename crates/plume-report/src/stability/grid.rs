//! The stability grid chart, as SVG and PNG: one row per scene, one block of columns
//! per engine, one column per dt; each cell coloured by status and labelled with the
//! energy gain (stable, drifting), the time of failure (diverged) or `skip`.
//!
//! Drawn with plotters' primitives in pixel coordinates (there are no axes), with the
//! font machinery of the other charts ([`crate::charts`]).

use super::{short, StabilityReport, StabilityRow, StabilityStatus};
use crate::draw::{chart_error, register_font, write_rgb_png, DrawResult, FAMILY};
use crate::error::ReportError;
use crate::labels::dt_label;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

const MARGIN: i32 = 20;
const LABEL_W: i32 = 200;
const CELL_W: i32 = 58;
const CELL_H: i32 = 40;
/// Space between two engines' blocks of columns.
const GAP: i32 = 10;
const TITLE_H: i32 = 50;
/// Engine names, then dt labels.
const HEADER_H: i32 = 56;
const LEGEND_H: i32 = 70;

const STABLE: RGBColor = RGBColor(161, 217, 155);
const DRIFTING: RGBColor = RGBColor(253, 208, 120);
const DIVERGED: RGBColor = RGBColor(239, 101, 88);
const SKIPPED: RGBColor = RGBColor(200, 200, 200);
const NOT_RUN: RGBColor = RGBColor(248, 248, 248);

fn fill(status: Option<&StabilityStatus>) -> RGBColor {
    match status {
        None => NOT_RUN,
        Some(StabilityStatus::Stable) => STABLE,
        Some(StabilityStatus::Drifting) => DRIFTING,
        Some(StabilityStatus::Diverged { .. }) => DIVERGED,
        Some(StabilityStatus::Skipped { .. }) => SKIPPED,
    }
}

/// A cell's label: the energy gain, `t=0.35` for a divergence, `skip`.
fn label(row: &StabilityRow) -> String {
    match &row.status {
        StabilityStatus::Stable | StabilityStatus::Drifting => {
            row.energy_gain.map_or("-".into(), |d| {
                if d == 0.0 {
                    "0".into()
                } else {
                    format!("{d:.0e}")
                }
            })
        }
        StabilityStatus::Diverged { time, .. } => format!("t={}", short(*time)),
        StabilityStatus::Skipped { .. } => "skip".into(),
    }
}

impl StabilityReport {
    fn grid_size(&self) -> (u32, u32) {
        let block = self.dts.len() as i32 * CELL_W;
        let w = 2 * MARGIN + LABEL_W + self.engines.len() as i32 * (block + GAP);
        let h = 2 * MARGIN + TITLE_H + HEADER_H + self.scenes.len() as i32 * CELL_H + LEGEND_H;
        (w.max(700) as u32, h as u32)
    }

    /// Write the grid as `stability.svg` and `stability.png` into `dir` (created if
    /// missing). Returns the paths written.
    pub fn write_chart(&self, dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, ReportError> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
            path: dir.to_owned(),
            source,
        })?;
        if !register_font() {
            return Err(ReportError::Chart {
                path: dir.to_owned(),
                reason: "the shipped font (assets/DejaVuSans.ttf) does not parse".into(),
            });
        }
        let size = self.grid_size();
        let svg = dir.join("stability.svg");
        {
            let root = SVGBackend::new(&svg, size).into_drawing_area();
            self.draw_grid(&root)
                .and_then(|()| Ok(root.present()?))
                .map_err(|e| chart_error(&svg, e))?;
        }
        let png = dir.join("stability.png");
        let mut rgb = vec![0u8; (size.0 * size.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            self.draw_grid(&root)
                .and_then(|()| Ok(root.present()?))
                .map_err(|e| chart_error(&png, e))?;
        }
        write_rgb_png(&png, size, &rgb)?;
        Ok(vec![svg, png])
    }

    fn draw_grid<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let text = |size: u32, h: HPos| {
            (FAMILY, size)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(h, VPos::Center))
        };
        root.draw(&Text::new(
            "Stability: status per stress scene × engine × dt (cell: energy gain in E_s, or time of failure in s)",
            (MARGIN, MARGIN + TITLE_H / 2),
            text(20, HPos::Left),
        ))?;
        let block = self.dts.len() as i32 * CELL_W;
        let x_of =
            |e: usize, d: usize| MARGIN + LABEL_W + e as i32 * (block + GAP) + d as i32 * CELL_W;
        let top = MARGIN + TITLE_H;
        for (e, engine) in self.engines.iter().enumerate() {
            let x = x_of(e, 0);
            root.draw(&Text::new(
                engine.label(),
                (x + block / 2, top + 14),
                text(15, HPos::Center),
            ))?;
            for (d, &dt) in self.dts.iter().enumerate() {
                root.draw(&Text::new(
                    dt_label(dt),
                    (x_of(e, d) + CELL_W / 2, top + 40),
                    text(12, HPos::Center),
                ))?;
            }
        }
        let grid_top = top + HEADER_H;
        for (s, scene) in self.scenes.iter().enumerate() {
            let y = grid_top + s as i32 * CELL_H;
            root.draw(&Text::new(
                scene.name.clone(),
                (MARGIN, y + CELL_H / 2),
                text(15, HPos::Left),
            ))?;
            for (e, &engine) in self.engines.iter().enumerate() {
                for (d, &dt) in self.dts.iter().enumerate() {
                    let x = x_of(e, d);
                    let row = self.row(&scene.name, engine, dt);
                    let corners = [(x + 1, y + 1), (x + CELL_W - 1, y + CELL_H - 1)];
                    root.draw(&Rectangle::new(
                        corners,
                        fill(row.map(|r| &r.status)).filled(),
                    ))?;
                    if let Some(row) = row {
                        root.draw(&Text::new(
                            label(row),
                            (x + CELL_W / 2, y + CELL_H / 2),
                            text(12, HPos::Center),
                        ))?;
                    }
                }
            }
        }
        let y = grid_top + self.scenes.len() as i32 * CELL_H + LEGEND_H / 2;
        let mut x = MARGIN;
        let entries = [
            (
                STABLE,
                format!("stable (energy gain ≤ {} E_s)", self.drift_tolerance),
            ),
            (DRIFTING, "drifting (finite, gain above that)".to_owned()),
            (DIVERGED, "diverged (a step failed)".to_owned()),
            (
                SKIPPED,
                format!("skipped (over the {} s budget)", self.budget_s),
            ),
            (NOT_RUN, "not run".to_owned()),
        ];
        for (color, name) in entries {
            root.draw(&Rectangle::new(
                [(x, y - 9), (x + 18, y + 9)],
                color.filled(),
            ))?;
            root.draw(&Rectangle::new(
                [(x, y - 9), (x + 18, y + 9)],
                BLACK.mix(0.4),
            ))?;
            root.draw(&Text::new(name.clone(), (x + 26, y), text(14, HPos::Left)))?;
            x += 40 + 8 * name.chars().count() as i32;
        }
        Ok(())
    }
}
