//! SVG plots of a run, drawn with plotters' SVG backend:
//!
//! - `map.svg`: walls and boxes, the planned and the driven base paths, the obstacle centroids
//!   the controller used;
//! - `clearance.svg`: the true clearance of the robot centre over time against d_safe;
//! - `joints.svg`: torso and arm joints (solid) against their references (pale);
//! - `solve_time.svg`: solve time per control step;
//! - `overview.svg`: the four in one figure.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::run::Run;
use crate::world::{Aabb, Segment, World};

/// A plot that could not be drawn or written.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "plot: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn pe<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

/// The largest |coordinate| on a plot's axis (m, s, rad): beyond it, values are clipped.
/// plotters' key points loop forever on an axis from -1e308 to 1e308.
pub const AXIS_LIMIT: f64 = 1e9;

/// How far (m) around the robot's path the map shows the world (the LIDAR's range).
pub const MAP_MARGIN: f64 = 25.0;

/// The axis range of `values` padded by `pad`: the finite ones, clipped to [`AXIS_LIMIT`];
/// `-1..1` without any.
pub(crate) fn axis(values: impl IntoIterator<Item = f64>, pad: f64) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(-AXIS_LIMIT, AXIS_LIMIT))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo - pad)..(hi + pad)
    } else if lo.is_finite() {
        (lo - pad.max(1.0))..(lo + pad.max(1.0))
    } else {
        -1.0..1.0
    }
}

fn span(lo: f64, hi: f64, pad: f64) -> std::ops::Range<f64> {
    axis([lo, hi], pad)
}

/// The part of the world a map shows: the finite `points` (the robot's path) and the world
/// within [`MAP_MARGIN`] of them, clipped. Returns the walls and boxes clipped to that window and
/// the window's axes.
pub(crate) type MapView = (Vec<Segment>, Vec<Aabb>, std::ops::Range<f64>, std::ops::Range<f64>);

pub(crate) fn map_view(world: &World, points: &[(f64, f64)], pad: f64) -> MapView {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|(x, y)| (x.clamp(-AXIS_LIMIT, AXIS_LIMIT), y.clamp(-AXIS_LIMIT, AXIS_LIMIT)))
        .collect();
    let (xs, ys) =
        (axis(finite.iter().map(|p| p.0), MAP_MARGIN), axis(finite.iter().map(|p| p.1), MAP_MARGIN));
    let walls: Vec<Segment> =
        world.walls.iter().filter_map(|w| w.clip(xs.start, xs.end, ys.start, ys.end)).collect();
    let boxes: Vec<Aabb> = world
        .boxes
        .iter()
        .filter(|b| b.x1 >= xs.start && b.x0 <= xs.end && b.y1 >= ys.start && b.y0 <= ys.end)
        .map(|b| Aabb {
            x0: b.x0.max(xs.start),
            x1: b.x1.min(xs.end),
            y0: b.y0.max(ys.start),
            y1: b.y1.min(ys.end),
            ..*b
        })
        .collect();
    let x_all = finite
        .iter()
        .map(|p| p.0)
        .chain(walls.iter().flat_map(|w| [w.x0, w.x1]))
        .chain(boxes.iter().flat_map(|b| [b.x0, b.x1]));
    let y_all = finite
        .iter()
        .map(|p| p.1)
        .chain(walls.iter().flat_map(|w| [w.y0, w.y1]))
        .chain(boxes.iter().flat_map(|b| [b.y0, b.y1]));
    let (x, y) = (axis(x_all.collect::<Vec<_>>(), pad), axis(y_all.collect::<Vec<_>>(), pad));
    (walls, boxes, x, y)
}

fn draw_map(area: &Area<'_>, run: &Run) -> Result<(), PlotError> {
    let path: Vec<(f64, f64)> =
        run.steps.iter().flat_map(|s| [(s.x[0], s.x[1]), (s.xref[0], s.xref[1])]).collect();
    let (walls, boxes, xs, ys) = map_view(&run.world, &path, 0.3);
    let mut chart = ChartBuilder::on(area)
        .caption("Map: planned and driven base paths", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(xs.clone(), ys.clone())
        .map_err(pe)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(pe)?;
    for w in &walls {
        chart
            .draw_series(LineSeries::new([(w.x0, w.y0), (w.x1, w.y1)], BLACK.stroke_width(3)))
            .map_err(pe)?;
    }
    chart
        .draw_series(
            boxes.iter().map(|b| Rectangle::new([(b.x0, b.y0), (b.x1, b.y1)], BLACK.mix(0.35).filled())),
        )
        .map_err(pe)?;
    let mut seen = std::collections::BTreeSet::new();
    let inside = |&(x, y): &(f64, f64)| xs.contains(&x) && ys.contains(&y);
    let centroids: Vec<(f64, f64)> = run
        .steps
        .iter()
        .flat_map(|s| s.centroids.iter())
        .filter(|c| seen.insert((c[0].to_bits(), c[1].to_bits())))
        .map(|c| (c[0], c[1]))
        .filter(inside)
        .collect();
    let clip = |(x, y): (f64, f64)| (x.clamp(xs.start, xs.end), y.clamp(ys.start, ys.end));
    chart
        .draw_series(centroids.iter().map(|&p| Circle::new(p, 2, RGBColor(230, 120, 0).filled())))
        .map_err(pe)?
        .label("obstacle centroids")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, RGBColor(230, 120, 0).filled()));
    chart
        .draw_series(LineSeries::new(
            run.steps.iter().map(|s| clip((s.xref[0], s.xref[1]))),
            BLUE.stroke_width(2),
        ))
        .map_err(pe)?
        .label("plan")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(run.steps.iter().map(|s| clip((s.x[0], s.x[1]))), RED.stroke_width(2)))
        .map_err(pe)?
        .label("driven")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(pe)?;
    Ok(())
}

fn draw_clearance(area: &Area<'_>, run: &Run) -> Result<(), PlotError> {
    let t_end = run.steps.last().map_or(1.0, |s| s.t).max(run.dt);
    let d = run.config.d_safe;
    let top = run.steps.iter().map(|s| s.clearance).fold(d, f64::max).min(8.0 * d).max(1.5 * d);
    let mut chart = ChartBuilder::on(area)
        .caption("True clearance of the robot centre", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..t_end, 0.0..top)
        .map_err(pe)?;
    chart.configure_mesh().x_desc("t (s)").y_desc("clearance (m)").draw().map_err(pe)?;
    chart
        .draw_series(LineSeries::new([(0.0, d), (t_end, d)], BLACK.stroke_width(2)))
        .map_err(pe)?
        .label(format!("d_safe = {d} m"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(LineSeries::new([(0.0, d - 0.02), (t_end, d - 0.02)], BLACK.mix(0.4)))
        .map_err(pe)?
        .label("d_safe - 0.02 m")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
    chart
        .draw_series(LineSeries::new(
            run.steps.iter().map(|s| (s.t, s.clearance.min(top))),
            RED.stroke_width(2),
        ))
        .map_err(pe)?
        .label("clearance")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(pe)?;
    Ok(())
}

fn draw_joints(area: &Area<'_>, run: &Run) -> Result<(), PlotError> {
    let t_end = run.steps.last().map_or(1.0, |s| s.t).max(run.dt);
    let nx = run.state_names.len();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &run.steps {
        for j in 3..nx {
            lo = lo.min(s.x[j]).min(s.xref[j]);
            hi = hi.max(s.x[j]).max(s.xref[j]);
        }
    }
    let mut chart = ChartBuilder::on(area)
        .caption("Joints (solid) and references (pale)", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..t_end, span(lo, hi, 0.1))
        .map_err(pe)?;
    chart.configure_mesh().x_desc("t (s)").y_desc("position (rad, m)").draw().map_err(pe)?;
    for j in 3..nx {
        let color = Palette99::pick(j - 3).to_rgba();
        chart
            .draw_series(LineSeries::new(
                run.steps.iter().map(|s| (s.t, s.xref[j])),
                color.mix(0.35).stroke_width(4),
            ))
            .map_err(pe)?;
        chart
            .draw_series(LineSeries::new(run.steps.iter().map(|s| (s.t, s.x[j])), color.stroke_width(1)))
            .map_err(pe)?
            .label(run.state_names[j])
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 11))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(pe)?;
    Ok(())
}

fn draw_solve_time(area: &Area<'_>, run: &Run) -> Result<(), PlotError> {
    let t_end = run.steps.last().map_or(1.0, |s| s.t).max(run.dt);
    let top = run.steps.iter().map(|s| 1e3 * s.solve_time).fold(0.0, f64::max).max(1e-3) * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption("Solve time per control step", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..t_end, 0.0..top)
        .map_err(pe)?;
    chart.configure_mesh().x_desc("t (s)").y_desc("solve time (ms)").draw().map_err(pe)?;
    chart
        .draw_series(LineSeries::new(
            run.steps.iter().map(|s| (s.t, 1e3 * s.solve_time)),
            BLUE.stroke_width(1),
        ))
        .map_err(pe)?;
    chart
        .draw_series(run.steps.iter().map(|s| Circle::new((s.t, 1e3 * s.solve_time), 2, BLUE.filled())))
        .map_err(pe)?;
    Ok(())
}

/// The files [`write_plots`] writes.
pub const FILES: [&str; 5] = ["map.svg", "clearance.svg", "joints.svg", "solve_time.svg", "overview.svg"];

type Draw = fn(&Area<'_>, &Run) -> Result<(), PlotError>;

const PLOTS: [(&str, Draw); 4] = [
    ("map.svg", draw_map),
    ("clearance.svg", draw_clearance),
    ("joints.svg", draw_joints),
    ("solve_time.svg", draw_solve_time),
];

/// Draws one SVG of `size` into a string with `draw`.
pub(crate) fn svg(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        draw(&root)?;
        root.present().map_err(pe)?;
    }
    Ok(text)
}

/// Writes `text` to `path` atomically ([`crate::files::write_atomic`]).
pub(crate) fn write_svg(path: &Path, text: &str) -> Result<(), PlotError> {
    crate::files::write_atomic(path, text.as_bytes())
        .map_err(|e| PlotError(format!("cannot write `{}`: {e}", path.display())))
}

/// Writes the plots of `run` into `dir` (created if needed), each atomically; returns the paths
/// written.
///
/// # Errors
/// When a plot cannot be drawn or written.
pub fn write_plots(run: &Run, dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, PlotError> {
    let dir = dir.as_ref();
    crate::files::create_dir_all(dir).map_err(pe)?;
    let mut written = Vec::new();
    for (name, draw) in PLOTS {
        let path = dir.join(name);
        write_svg(&path, &svg((900, 600), |root| draw(root, run))?)?;
        written.push(path);
    }
    let path = dir.join("overview.svg");
    let text = svg((1600, 1000), |root| {
        for (area, (_, draw)) in root.split_evenly((2, 2)).iter().zip(PLOTS) {
            draw(area, run)?;
        }
        Ok(())
    })?;
    write_svg(&path, &text)?;
    written.push(path);
    Ok(written)
}
