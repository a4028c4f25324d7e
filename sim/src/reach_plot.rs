//! SVG plots of the reach scenario, both modes in each:
//!
//! - `reach_top.svg`: the boxes from above, the base paths and the end-effector paths, the target;
//! - `reach_side.svg`: the x–z plane, the boxes' side views and the arm's spheres at a few
//!   instants of the whole-body run;
//! - `reach_clearance.svg`: the true clearance of every body over time against its margin;
//! - `reach_ee_error.svg`: the end-effector error over time against 2 cm;
//! - `reach_solve_time.svg`: the solve time per step.

use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::plot::{svg, write_svg, PlotError};
use crate::reach::{ReachConfig, ReachRun};
use crate::world::World;

fn pe<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

const WB: RGBColor = RGBColor(200, 30, 30);
const SEQ: RGBColor = RGBColor(30, 80, 200);

fn range(values: impl Iterator<Item = f64>, pad: f64) -> std::ops::Range<f64> {
    crate::plot::axis(values, pad)
}

type Root<'b> = DrawingArea<SVGBackend<'b>, plotters::coord::Shift>;

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart with the plots' common layout, its mesh and axis labels drawn.
fn chart<'a, 'b>(
    root: &'a Root<'b>,
    caption: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    labels: (&str, &str),
) -> Result<Chart<'a, 'b>, PlotError> {
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(x, y)
        .map_err(pe)?;
    chart.configure_mesh().x_desc(labels.0).y_desc(labels.1).draw().map_err(pe)?;
    Ok(chart)
}

/// The legend, top right.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<(), PlotError> {
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(pe)
}

/// The runs' names and colours, in order (whole-body, then drive-then-reach).
const RUNS: [(RGBColor, &str); 2] = [(WB, "whole-body"), (SEQ, "drive-then-reach")];

fn top(root: &Root<'_>, world: &World, targets: &[[f64; 3]], runs: &[&ReachRun]) -> Result<(), PlotError> {
    // The boxes near the paths, clipped (the walls are not drawn here).
    let path: Vec<(f64, f64)> = runs
        .iter()
        .flat_map(|r| r.steps.iter().map(|s| (s.x[0], s.x[1])))
        .chain(targets.iter().map(|t| (t[0], t[1])))
        .collect();
    let boxes_only = World { walls: Vec::new(), ..world.clone() };
    let (_, boxes, xs, ys) = crate::plot::map_view(&boxes_only, &path, 0.3);
    let caption = "Top view: base (thick) and end-effector (thin) paths";
    let mut chart = chart(root, caption, xs, ys, ("x (m)", "y (m)"))?;
    chart
        .draw_series(boxes.iter().map(|b| {
            let shade = if b.z0 > 0.5 { 0.2 } else { 0.4 };
            Rectangle::new([(b.x0, b.y0), (b.x1, b.y1)], BLACK.mix(shade).filled())
        }))
        .map_err(pe)?;
    for (run, (color, name)) in runs.iter().zip(RUNS) {
        chart
            .draw_series(LineSeries::new(run.steps.iter().map(|s| (s.x[0], s.x[1])), color.stroke_width(3)))
            .map_err(pe)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
        let ee = run.steps.iter().filter(|s| s.ee[0].is_finite()).map(|s| (s.ee[0], s.ee[1]));
        chart.draw_series(LineSeries::new(ee, color.stroke_width(1))).map_err(pe)?;
    }
    chart
        .draw_series(targets.iter().map(|t| Cross::new((t[0], t[1]), 8, BLACK.stroke_width(2))))
        .map_err(pe)?;
    legend(&mut chart)?;
    Ok(())
}

fn side(
    root: &Root<'_>,
    world: &World,
    targets: &[[f64; 3]],
    run: &ReachRun,
    radii: &[f64],
) -> Result<(), PlotError> {
    let path: Vec<(f64, f64)> = run.steps.iter().map(|s| (s.x[0], s.x[1])).collect();
    let boxes_only = World { walls: Vec::new(), ..world.clone() };
    let (_, boxes, _, _) = crate::plot::map_view(&boxes_only, &path, 0.3);
    let xs = boxes.iter().flat_map(|b| [b.x0, b.x1]).chain(run.steps.iter().map(|s| s.x[0]));
    let caption = "Side view (x-z, y dropped): the arm's spheres to scale, start to reach (whole-body)";
    let mut chart = chart(root, caption, range(xs, 0.3), 0.0..1.6, ("x (m)", "z (m)"))?;
    chart
        .draw_series(
            boxes.iter().map(|b| Rectangle::new([(b.x0, b.z0), (b.x1, b.z1)], BLACK.mix(0.35).filled())),
        )
        .map_err(pe)?;
    // The view drops y: each box says where it lies across the path.
    chart
        .draw_series(boxes.iter().map(|b| {
            Text::new(
                format!("y {:.2} to {:.2} m", b.y0, b.y1),
                (b.x0, b.z1 + 0.07),
                ("sans-serif", 13).into_font().color(&BLACK.mix(0.7)),
            )
        }))
        .map_err(pe)?;
    // Six instants spread over the approach (from the start to the step the target is reached,
    // or over the whole run when it is not), and the last step.
    let n = run.steps.len();
    let reached =
        run.reach_time(0.02).map_or(n.saturating_sub(1), |t| ((t / run.dt).round() as usize).min(n - 1));
    let mut picks: Vec<usize> = (0..6).map(|i| i * reached / 5).collect();
    picks.push(n.saturating_sub(1));
    picks.dedup();
    for (i, &k) in picks.iter().enumerate() {
        let Some(s) = run.steps.get(k) else { continue };
        let shade = 0.25 + 0.75 * i as f64 / (picks.len().max(2) - 1) as f64;
        // Each sphere to scale (its radius in the plot's metres), as the x-z section through
        // its centre.
        for (p, &r) in s.spheres.iter().zip(radii) {
            let outline: Vec<(f64, f64)> = (0..=32)
                .map(|j| {
                    let a = j as f64 * std::f64::consts::TAU / 32.0;
                    (p[0] + r * a.cos(), p[2] + r * a.sin())
                })
                .collect();
            chart.draw_series([PathElement::new(outline, WB.mix(shade).stroke_width(2))]).map_err(pe)?;
        }
        chart
            .draw_series(LineSeries::new(s.spheres.iter().map(|p| (p[0], p[2])), WB.mix(shade)))
            .map_err(pe)?;
    }
    chart
        .draw_series(targets.iter().map(|t| Cross::new((t[0], t[2]), 8, BLACK.stroke_width(2))))
        .map_err(pe)?;
    Ok(())
}

fn over_time(
    root: &Root<'_>,
    caption: &str,
    y_desc: &str,
    runs: &[&ReachRun],
    value: impl Fn(&crate::reach::ReachStep) -> Vec<f64>,
    lines: &[(f64, &str)],
) -> Result<(), PlotError> {
    let t_end = runs.iter().map(|r| r.steps.len() as f64 * r.dt).fold(1.0, f64::max);
    let all = runs
        .iter()
        .flat_map(|r| r.steps.iter().flat_map(&value))
        .filter(|v| v.is_finite())
        .chain(lines.iter().map(|l| l.0));
    let mut chart = chart(root, caption, 0.0..t_end, range(all, 0.01), ("t (s)", y_desc))?;
    for &(y, name) in lines {
        chart
            .draw_series(LineSeries::new([(0.0, y), (t_end, y)], BLACK.mix(0.6)))
            .map_err(pe)?
            .label(name)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
    }
    for (run, (color, name)) in runs.iter().zip(RUNS) {
        let width = run.steps.first().map_or(0, |s| value(s).len());
        for b in 0..width {
            let series = LineSeries::new(
                run.steps
                    .iter()
                    .enumerate()
                    .map(|(i, s)| ((i + 1) as f64 * run.dt, value(s)[b]))
                    .filter(|p| p.1.is_finite()),
                color.mix(if b == 0 { 1.0 } else { 0.6 }),
            );
            let drawn = chart.draw_series(series).map_err(pe)?;
            if b == 0 {
                drawn.label(name).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            }
        }
    }
    legend(&mut chart)?;
    Ok(())
}

/// The files [`write_plots`] writes.
pub const FILES: [&str; 5] =
    ["reach_top.svg", "reach_side.svg", "reach_clearance.svg", "reach_ee_error.svg", "reach_solve_time.svg"];

/// Writes the reach plots into `dir` (created if needed), each atomically; returns their paths.
///
/// # Errors
/// When a plot cannot be drawn or written.
pub fn write_plots(
    dir: impl AsRef<Path>,
    world: &World,
    config: &ReachConfig,
    whole_body: &ReachRun,
    sequential: &ReachRun,
    radii: &[f64],
    margin: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    write_plots_of(dir.as_ref(), &FILES, world, &[config.target], &[whole_body, sequential], radii, margin)
}

/// The plots of one or two runs (the second: drive-then-reach) against `targets`, under the
/// names `files` (top, side, clearance, end-effector error, solve time); the side view and the
/// end-effector error are drawn only when the runs have spheres and targets.
///
/// # Errors
/// When a plot cannot be drawn or written.
pub fn write_plots_of(
    dir: &Path,
    files: &[&str; 5],
    world: &World,
    targets: &[[f64; 3]],
    runs: &[&ReachRun],
    radii: &[f64],
    margin: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    crate::files::create_dir_all(dir).map_err(pe)?;
    if runs.is_empty() || runs.iter().any(|r| r.steps.is_empty()) {
        return Err(PlotError("nothing to plot: a run has no steps".into()));
    }
    let mut written = Vec::new();
    let mut put = |name: &str, text: String| -> Result<(), PlotError> {
        let path = dir.join(name);
        write_svg(&path, &text)?;
        written.push(path);
        Ok(())
    };
    put(files[0], svg((900, 600), |r| top(r, world, targets, runs))?)?;
    if !radii.is_empty() {
        put(files[1], svg((900, 500), |r| side(r, world, targets, runs[0], radii))?)?;
    }
    put(
        files[2],
        svg((900, 450), |r| {
            over_time(
                r,
                "True clearance of every body (base first, then the spheres)",
                "clearance (m)",
                runs,
                |s| s.clearance.clone(),
                &[(margin, "sphere margin"), (0.0, "contact")],
            )
        })?,
    )?;
    if !targets.is_empty() {
        put(
            files[3],
            svg((900, 450), |r| {
                over_time(r, "End-effector error", "error (m)", runs, |s| vec![s.ee_error], &[(0.02, "2 cm")])
            })?,
        )?;
    }
    put(
        files[4],
        svg((900, 450), |r| {
            over_time(r, "Solve time per step", "solve time (ms)", runs, |s| vec![s.solve_time * 1e3], &[])
        })?,
    )?;
    Ok(written)
}

/// One plot of a value over time for one or two runs (whole-body, then drive-then-reach), with
/// horizontal reference `lines`, written atomically to `path`.
///
/// # Errors
/// When it cannot be drawn or written.
pub fn write_series(
    path: &Path,
    caption: &str,
    y_desc: &str,
    runs: &[&ReachRun],
    value: impl Fn(&crate::reach::ReachStep) -> Vec<f64>,
    lines: &[(f64, &str)],
) -> Result<(), PlotError> {
    if runs.is_empty() || runs.iter().any(|r| r.steps.is_empty()) {
        return Err(PlotError("nothing to plot: a run has no steps".into()));
    }
    write_svg(path, &svg((900, 450), |r| over_time(r, caption, y_desc, runs, &value, lines))?)
}
