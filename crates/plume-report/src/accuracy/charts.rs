//! The two charts of a report, each as SVG and PNG: the work-precision chart (error
//! against wall time, log-log, one line per engine, points labelled by dt) and the
//! energy-drift chart (max |E − E₀| against the step rate, log-log). rapier's rows
//! are series of their own (`rapier-f64`, `rapier-f64-x4`).
//!
//! Both backends lay text out with the DejaVu Sans shipped in `assets/`; the bitmap
//! backend also rasterises it (ab_glyph), so no system font is needed. The SVG names
//! the family `sans-serif`, which any viewer has.

use super::report::{AccuracyReport, Row, Status};
use crate::draw::{chart_error, register_font, write_rgb_png, DrawResult, FAMILY};
use crate::error::ReportError;
use crate::labels::dt_label;
use crate::Engine;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const SIZE: (u32, u32) = (1100, 760);

/// One colour per integrator, in [`plume_core::Integrator::ALL`] order (matplotlib's
/// tab10, distinguishable for most colour-blind readers).
const COLORS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// Which chart to draw.
#[derive(Clone, Copy, Debug)]
enum Which {
    Accuracy,
    Energy,
}

impl AccuracyReport {
    /// Write `accuracy.svg`, `accuracy.png`, `energy.svg` and `energy.png` into `dir`
    /// (created if missing). Returns the paths written.
    pub fn write_charts(&self, dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, ReportError> {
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
        let mut written = Vec::new();
        for (name, which) in [("accuracy", Which::Accuracy), ("energy", Which::Energy)] {
            let svg = dir.join(format!("{name}.svg"));
            let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
            self.draw(which, &root)
                .and_then(|()| Ok(root.present()?))
                .map_err(|e| chart_error(&svg, e))?;
            drop(root);
            written.push(svg);
            let png = dir.join(format!("{name}.png"));
            self.write_png(which, &png)?;
            written.push(png);
        }
        Ok(written)
    }

    fn write_png(&self, which: Which, path: &Path) -> Result<(), ReportError> {
        let (w, h) = SIZE;
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
            self.draw(which, &root)
                .and_then(|()| Ok(root.present()?))
                .map_err(|e| chart_error(path, e))?;
        }
        write_rgb_png(path, SIZE, &rgb)
    }

    fn draw<DB: DrawingBackend>(&self, which: Which, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        match which {
            Which::Accuracy => self.draw_accuracy(root)?,
            Which::Energy => self.draw_energy(root)?,
        }
        Ok(())
    }

    /// Rows grouped by engine (in report order), each with its label and colour.
    fn series(&self) -> Vec<(String, RGBColor, Vec<&Row>)> {
        let mut out: Vec<(String, RGBColor, Vec<&Row>)> = Vec::new();
        for row in &self.rows {
            let label = row.engine.label();
            match out.iter_mut().find(|(l, ..)| *l == label) {
                Some(entry) => entry.2.push(row),
                None => out.push((label, color_of(row.engine), vec![row])),
            }
        }
        for (.., rows) in &mut out {
            // Largest dt first: a line runs from cheap and coarse to dear and fine.
            rows.sort_by(|a, b| b.dt.total_cmp(&a.dt));
        }
        out
    }

    fn draw_accuracy<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let point = |r: &Row| match (r.wall_per_sim_s, r.error) {
            (Some(w), Some(e)) if w > 0.0 && e > 0.0 && e.is_finite() => Some((w, e)),
            _ => None,
        };
        let series: Vec<_> = self
            .series()
            .into_iter()
            .map(|(name, color, rows)| {
                let pts: Vec<_> = rows
                    .iter()
                    .filter_map(|r| point(r).map(|p| (p, *r)))
                    .collect();
                (name, color, pts)
            })
            .collect();
        let caption = format!(
            "{}: state error at t = {} s against wall time",
            self.title, self.horizon
        );
        let all: Vec<(f64, f64)> = series
            .iter()
            .flat_map(|(.., pts)| pts.iter().map(|(p, _)| *p))
            .collect();
        let d = self.reference.disagreement;
        let floor = (d.is_finite() && d > 0.0).then_some(d);
        let Some((x_range, y_range)) = log_ranges(&all, floor, 1.6, 5.0) else {
            return no_data(root, &caption);
        };
        let mut chart = ChartBuilder::on(root)
            .caption(caption, (FAMILY, 24))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(85)
            .build_cartesian_2d(x_range.clone().log_scale(), y_range.log_scale())?;
        chart
            .configure_mesh()
            .x_desc("wall time per simulated second [s]   (lower left is better)")
            .y_desc("state error: max |Δq|, |Δqd| against the reference")
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()?;
        if let Some(d) = floor {
            let grey = RGBColor(120, 120, 120);
            chart
                .draw_series(DashedLineSeries::new(
                    [(x_range.start, d), (x_range.end, d)],
                    8,
                    6,
                    grey.stroke_width(1),
                ))?
                .label(if self.reference.converged() {
                    format!("reference: RK4 dt vs dt/2 ({d:.0e})")
                } else {
                    format!("reference: RK4 dt vs dt/2 ({d:.0e}); hollow = not resolved")
                })
                .legend(move |(x, y)| {
                    DashedPathElement::new([(x, y), (x + 24, y)], 5, 3, grey.stroke_width(1))
                });
        }
        for ((name, color, pts), (.., rows)) in series.iter().zip(self.series()) {
            let color = *color;
            legend_entry(&mut chart, name, color)?;
            for segment in segments(&rows, point) {
                chart.draw_series(LineSeries::new(segment, color.stroke_width(2)))?;
            }
            chart.draw_series(pts.iter().map(|(p, row)| {
                // A hollow marker: the reference cannot resolve this error.
                let style = if row.status == Status::ReferenceNotConverged {
                    color.stroke_width(2)
                } else {
                    color.filled()
                };
                EmptyElement::at(*p)
                    + Circle::new((0, 0), 4, style)
                    + Text::new(
                        dt_label(row.dt),
                        (6, -16),
                        (FAMILY, 12).into_font().color(&color),
                    )
            }))?;
        }
        // Lower left is empty on a work-precision chart: no scheme is both cheap and
        // accurate.
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.5))
            .label_font((FAMILY, 15))
            .draw()?;
        Ok(())
    }

    fn draw_energy<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let unit = self.energy_unit.symbol();
        let series: Vec<_> = self
            .series()
            .into_iter()
            .map(|(name, color, rows)| {
                let pts: Vec<(f64, f64)> = rows.iter().filter_map(|r| drift_point(r)).collect();
                (name, color, pts)
            })
            .collect();
        let caption = format!("{}: energy drift over {} s", self.title, self.long_horizon);
        let all: Vec<(f64, f64)> = series.iter().flat_map(|(.., p)| p.clone()).collect();
        let Some((x_range, y_range)) = log_ranges(&all, None, 1.3, 5.0) else {
            return no_data(root, &caption);
        };
        // Ticks at the swept rates (1/dt), which are what the reader chose.
        let mut rates: Vec<f64> = all.iter().map(|p| p.0).collect();
        rates.sort_by(f64::total_cmp);
        rates.dedup();
        let mut chart = ChartBuilder::on(root)
            .caption(caption, (FAMILY, 24))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(85)
            .build_cartesian_2d(
                x_range.clone().log_scale().with_key_points(rates),
                y_range.clone().log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("steps per simulated second, 1/dt [Hz]")
            .y_desc(format!("max |E − E0| [{unit}]"))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()?;
        if x_range.start <= 60.0 && 60.0 <= x_range.end {
            let grey = RGBColor(120, 120, 120);
            chart.draw_series(DashedLineSeries::new(
                [(60.0, y_range.start), (60.0, y_range.end)],
                8,
                6,
                grey.stroke_width(1),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                "60 Hz",
                (60.0 * 1.04, y_range.start * 3.0),
                (FAMILY, 14).into_font().color(&grey),
            )))?;
        }
        for ((name, color, pts), (.., rows)) in series.iter().zip(self.series()) {
            let color = *color;
            legend_entry(&mut chart, name, color)?;
            for segment in segments(&rows, drift_point) {
                chart.draw_series(LineSeries::new(segment, color.stroke_width(2)))?;
            }
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))?;
            // A combination that diverged has no drift: mark it at the top.
            let top = y_range.end / 2.0;
            chart.draw_series(
                rows.iter()
                    .filter(|r| matches!(r.status, Status::Diverged { .. }))
                    .map(|r| {
                        EmptyElement::at((1.0 / r.dt, top))
                            + Cross::new((0, 0), 5, color.stroke_width(2))
                            + Text::new("diverged", (7, -6), (FAMILY, 12).into_font().color(&color))
                    }),
            )?;
        }
        // Lower left is empty: drift falls as the rate rises, so coarse steps with a
        // tiny drift do not occur.
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.5))
            .label_font((FAMILY, 15))
            .draw()?;
        Ok(())
    }
}

/// The energy chart's point of a row: (1/dt, drift). A drift of exactly 0 has no
/// place on a log axis: it is shown at 1e-16 units, below any f64 round-off of an
/// O(1) energy.
fn drift_point(r: &Row) -> Option<(f64, f64)> {
    r.energy_drift.map(|e| (1.0 / r.dt, e.max(1e-16)))
}

/// The stretches of consecutive rows that have a point: a line is broken where a
/// combination diverged or was skipped, rather than drawn across it.
fn segments(rows: &[&Row], point: impl Fn(&Row) -> Option<(f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for row in rows {
        match point(row) {
            Some(p) => out.last_mut().expect("never empty").push(p),
            None => out.push(Vec::new()),
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

/// A legend entry for an engine, even if it has nothing to draw.
fn legend_entry<DB: DrawingBackend, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    name: &str,
    color: RGBColor,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .draw_series(std::iter::empty::<PathElement<(X::ValueType, Y::ValueType)>>())?
        .label(name)
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], color.stroke_width(3)));
    Ok(())
}

/// rapier's series: tab10's grey for one substep, its cyan for more.
const RAPIER_COLORS: [RGBColor; 2] = [RGBColor(127, 127, 127), RGBColor(23, 190, 207)];

fn color_of(engine: Engine) -> RGBColor {
    match engine {
        Engine::Plume(integrator) => {
            let i = plume_core::Integrator::ALL
                .iter()
                .position(|i| i.name() == integrator.name())
                .unwrap_or(COLORS.len() - 1);
            COLORS[i]
        }
        Engine::Rapier { substeps: 1 } => RAPIER_COLORS[0],
        Engine::Rapier { .. } => RAPIER_COLORS[1],
    }
}

/// Log-axis ranges around `points` (and `extra_y`), padded by `x_pad` and `y_pad`
/// times on each side; `None` if there is nothing to show.
fn log_ranges(
    points: &[(f64, f64)],
    extra_y: Option<f64>,
    x_pad: f64,
    y_pad: f64,
) -> Option<(std::ops::Range<f64>, std::ops::Range<f64>)> {
    let fold = |f: fn(&(f64, f64)) -> f64| {
        points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (x0, x1) = fold(|p| p.0);
    let (mut y0, mut y1) = fold(|p| p.1);
    if let Some(e) = extra_y {
        (y0, y1) = (y0.min(e), y1.max(e));
    }
    if points.is_empty() || !(x0 > 0.0 && y0 > 0.0) {
        return None;
    }
    Some((x0 / x_pad..x1 * x_pad, y0 / y_pad..y1 * y_pad))
}

fn no_data<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, caption: &str) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.titled(caption, (FAMILY, 24))?.draw(&Text::new(
        "no finished runs to show",
        (40, 60),
        (FAMILY, 18),
    ))?;
    Ok(())
}

/// An axis tick: plain between 0.001 and 10⁴, else `1e-7`.
fn tick(v: f64) -> String {
    if (1e-3..1e4).contains(&v.abs()) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        format!("{v:.0e}")
    }
}
