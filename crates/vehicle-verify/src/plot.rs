//! Figures like the paper's Figs. 9 to 11, in three panels over time:
//!
//! 1. speed: the schedule inside its EPA tolerance band (±2 mph within ±1 s, [`epa::band`]) and
//!    the FMU in closed loop; bars along the time axis where a limit bound in the closed loop;
//! 2. the speed error `v − v_cycle`, inside the same band taken relative to the schedule, so an
//!    excursion shows as the curve leaving the band;
//! 3. force: the paper's demand as the staircase it is (each 1 Hz sample holds over the
//!    interval that ends at it), the force the closed loop applied, binding markers, and the
//!    measured limits; the axis is sized to the data and a limit far beyond it is named in a
//!    note instead of squashing the curves.
//!
//! Phases (WLTC's four, UDDS's two bags) are shaded alternately in every panel. Everything is
//! computed first (`Figure`), then drawn.
//!
//! Drawn with `plotters` into an RGB buffer and encoded with `png`, both pure Rust; the text is
//! DejaVu Sans (`font/DejaVuSans.ttf`, Debian's `fonts-dejavu-core`, licence in `font/LICENSE`),
//! embedded in the binary, so no system library or font is needed. Long traces are reduced to
//! their min/max envelope per pixel column, which keeps every peak visible.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use drive_cycles::Cycle;

use super::{CycleResult, VerifyError};
use crate::driver::Binding;
pub use crate::envelope::{COLUMNS, Envelope, envelope};
use crate::epa;
use crate::numbers::sig;

static FONT: &[u8] = include_bytes!("font/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Image size, px.
pub const SIZE: (u32, u32) = (1600, 1250);

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid (tested); a failure would only lose the text.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// One legend entry: label, colour, line width, dashed.
type Entry = (String, RGBColor, u32, bool);

/// Draws a legend as one row of entries in `area` (a strip above a chart), outside the data.
fn legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[Entry],
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let style = TextStyle::from((FAMILY, 20).into_font()).color(&BLACK);
    let (_, h) = area.dim_in_pixel();
    let y = h as i32 / 2;
    let mut x = 110;
    for (label, color, width, dashed) in entries {
        let stroke = color.stroke_width(*width);
        if *dashed {
            area.draw(&PathElement::new(vec![(x, y), (x + 12, y)], stroke))?;
            area.draw(&PathElement::new(vec![(x + 20, y), (x + 32, y)], stroke))?;
        } else {
            area.draw(&PathElement::new(vec![(x, y), (x + 32, y)], stroke))?;
        }
        area.draw(&Text::new(label.clone(), (x + 40, y - 11), style.clone()))?;
        let (tw, _) = area.estimate_text_size(label, &style)?;
        x += 40 + tw as i32 + 36;
    }
    Ok(())
}

fn err(path: &Path, e: impl std::fmt::Display) -> VerifyError {
    VerifyError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Draws `r`'s figure into `path` (PNG). `f_traction_max` and `f_brake_max` are drawn as limits.
pub fn draw(
    r: &CycleResult,
    f_traction_max: f64,
    f_brake_max: f64,
    path: &Path,
) -> Result<(), VerifyError> {
    register_font();
    let (w, h) = SIZE;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let fig = Figure::of(r, f_traction_max, f_brake_max);
    draw_into(r, &fig, &mut buf).map_err(|e| err(path, e))?;
    let file = std::fs::File::create(path).map_err(|source| VerifyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(|e| err(path, e))?;
    writer.write_image_data(&buf).map_err(|e| err(path, e))?;
    writer.finish().map_err(|e| err(path, e))?;
    Ok(())
}

/// The EPA band `(t, low, high)` in m/s, as a polyline that follows it to within 1e-6 s of its
/// corners: the band is the schedule's min/max over `[t − 1 s, t + 1 s]` ± 2 mph. A window end
/// crossing a sample (`t_i ± 1`) bends it, and so does the point where the two window ends'
/// speeds cross (a valley or a peak inside the window); those are found by bisection where the
/// band is not linear between two points.
pub fn band_points(cycle: &Cycle, tol: epa::Tolerance) -> Vec<(f64, f64, f64)> {
    let (t0, t1) = (cycle.start_s(), cycle.end_s());
    let mut ts: Vec<f64> = cycle
        .time_s()
        .iter()
        .flat_map(|&t| [t - tol.time_s, t, t + tol.time_s])
        .filter(|t| (t0..=t1).contains(t))
        .collect();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let at = |t: f64| {
        let (lo, hi) = epa::band(cycle, t, tol);
        (t, lo, hi)
    };
    let mut out = Vec::with_capacity(ts.len() * 2);
    for w in ts.windows(2) {
        out.push(at(w[0]));
        refine(&at, at(w[0]), at(w[1]), &mut out);
    }
    if let Some(&t) = ts.last() {
        out.push(at(t));
    }
    out
}

/// Pushes the points strictly between `a` and `b` where the band bends (bisection to 1e-6 s).
fn refine(
    at: &dyn Fn(f64) -> (f64, f64, f64),
    a: (f64, f64, f64),
    b: (f64, f64, f64),
    out: &mut Vec<(f64, f64, f64)>,
) {
    if b.0 - a.0 < 1e-6 {
        return;
    }
    let m = at(0.5 * (a.0 + b.0));
    let linear = |x: f64, y: f64, z: f64| (z - 0.5 * (x + y)).abs() <= 1e-12 * (1.0 + z.abs());
    if linear(a.1, b.1, m.1) && linear(a.2, b.2, m.2) {
        return;
    }
    refine(at, a, m, out);
    out.push(m);
    refine(at, m, b, out);
}

/// The band with its lower edge cut at 0 (a speed below 0 is not on the speed axis), with the
/// crossing points inserted so the cut edge stays exact.
fn clip_at_zero(band: &[(f64, f64, f64)]) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(band.len() + band.len() / 4);
    for (k, &(t, lo, hi)) in band.iter().enumerate() {
        if k > 0 {
            let (t0, lo0, hi0) = band[k - 1];
            if (lo0 < 0.0) != (lo < 0.0) && lo0 != lo {
                let f = lo0 / (lo0 - lo);
                out.push((t0 + f * (t - t0), 0.0, hi0 + f * (hi - hi0)));
            }
        }
        out.push((t, lo.max(0.0), hi));
    }
    out
}

/// The paper's demand as the step function it is: sample `i` is computed from the acceleration
/// of the interval that ends at it, so its value holds over `(t_{i−1}, t_i]`. Returns the corners
/// of that staircase (the first sample, which closes no interval, is a point).
pub fn demand_steps(ts: &[f64], fs: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * ts.len());
    if let (Some(&t), Some(&f)) = (ts.first(), fs.first()) {
        out.push((t, f));
    }
    for i in 1..ts.len().min(fs.len()) {
        out.push((ts[i - 1], fs[i]));
        out.push((ts[i], fs[i]));
    }
    out
}

/// A range plotters can lay ticks on: finite, within ±1e300 (so that its width is finite too),
/// and wide enough for its ticks to be distinct numbers (at least 1e-9 of its magnitude, and
/// 1e-12): plotters' tick search loops for ever on an infinite range, or on one narrower than
/// a few ulps of its ends (a car of `m_rot = 1e308` made verify hang there).
pub fn axis_range(lo: f64, hi: f64) -> (f64, f64) {
    const BIG: f64 = 1e300;
    let fix = |x: f64, default: f64| {
        if x.is_nan() {
            default
        } else {
            x.clamp(-BIG, BIG)
        }
    };
    let (mut lo, mut hi) = (fix(lo, 0.0), fix(hi, 1.0));
    if hi < lo {
        std::mem::swap(&mut lo, &mut hi);
    }
    let min_width = (1e-9 * lo.abs().max(hi.abs())).max(1e-12);
    if hi - lo < min_width {
        let mid = 0.5 * (lo + hi);
        (lo, hi) = (mid - min_width, mid + min_width);
    }
    (lo, hi)
}

/// The force axis: the data's range, padded, with a limit drawn inside it only if it lies
/// within `reach` (a fraction of the data's span) beyond the data; a limit farther out would
/// squash the curves into a strip, so it is named in a note instead.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceAxis {
    /// Axis range, N.
    pub lo: f64,
    /// Axis range, N.
    pub hi: f64,
    /// The limits on the axis: `(value, label)`.
    pub shown: Vec<(f64, String)>,
    /// The limits off the axis, as sentences.
    pub notes: Vec<String>,
}

impl ForceAxis {
    /// How far beyond the data (fraction of its span) a limit may be and still be drawn.
    pub const REACH: f64 = 0.3;

    /// The axis for data in `[dmin, dmax]` (0 always included) and the two limits.
    pub fn new(dmin: f64, dmax: f64, f_traction_max: f64, f_brake_max: f64) -> ForceAxis {
        let (mut lo, mut hi) = (dmin.min(0.0), dmax.max(0.0));
        let span = (hi - lo).max(1.0);
        let mut shown = Vec::new();
        let mut notes = Vec::new();
        let limits = [
            (
                f_traction_max,
                format!("traction limit +{} N", sig(f_traction_max)),
            ),
            (-f_brake_max, format!("brake limit −{} N", sig(f_brake_max))),
        ];
        for (value, label) in limits {
            if !value.is_finite() {
                continue;
            }
            let beyond = if value >= 0.0 { value - hi } else { lo - value };
            if beyond <= Self::REACH * span {
                (lo, hi) = (lo.min(value), hi.max(value));
                shown.push((value, label));
            } else {
                let (side, peak) = if value >= 0.0 {
                    ("above", dmax)
                } else {
                    ("below", -dmin)
                };
                notes.push(if peak > 0.0 {
                    format!(
                        "{label}: off the axis, {side} it ({}× the largest force drawn on that side, {} N)",
                        sig(value.abs() / peak),
                        sig(peak)
                    )
                } else {
                    format!("{label}: off the axis, {side} it (no force is drawn on that side)")
                });
            }
        }
        let pad = 0.06 * (hi - lo).max(1.0);
        let (lo, hi) = axis_range(lo - pad, hi + pad);
        ForceAxis {
            lo,
            hi,
            shown,
            notes,
        }
    }
}

/// A stretch where a limit bound in the closed loop, for the markers: `(start, end, limit)`.
type Marker = (f64, f64, Binding);

/// Everything the figure shows, computed before anything is drawn.
struct Figure {
    /// Schedule, km/h, at the cycle's samples.
    v_cycle: Vec<(f64, f64)>,
    /// FMU speed, km/h (envelope).
    v_fmu: Vec<(f64, f64)>,
    /// EPA band `(t, lo, hi)`, km/h.
    band: Vec<(f64, f64, f64)>,
    /// Speed error `v − v_cycle`, km/h (envelope).
    error: Vec<(f64, f64)>,
    /// The band relative to the schedule `(t, lo − v, hi − v)`, km/h.
    band_rel: Vec<(f64, f64, f64)>,
    /// Demand staircase, N.
    demand: Vec<(f64, f64)>,
    /// Applied `F_traction − F_brake`, N (envelope).
    applied: Vec<(f64, f64)>,
    /// Force axis.
    axis: ForceAxis,
    /// Binding stretches.
    markers: Vec<Marker>,
    /// Phases `(start, end, label)`.
    phases: Vec<(f64, f64, String)>,
    /// Time range, s.
    t0: f64,
    t1: f64,
    /// A graded cycle's grade along the schedule, %: `(t, grade)` corners of its steps.
    grade: Vec<(f64, f64)>,
    /// The cycle's samples, as the demand's legend names them (`1 Hz samples`).
    samples: String,
}

/// The cycle's sample spacing in words: `1 Hz samples`, `10 Hz samples`, or `samples every 0.5
/// to 2 s` when it varies.
pub fn sample_words(cycle: &Cycle) -> String {
    let ts = cycle.time_s();
    let (lo, hi) = ts
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        });
    if hi - lo <= 1e-9 * hi {
        let hz = 1.0 / hi;
        if (hz - hz.round()).abs() < 1e-6 && hz >= 1.0 {
            format!("{} Hz samples", sig(hz.round()))
        } else {
            format!("samples every {} s", sig(hi))
        }
    } else {
        format!("samples every {} to {} s", sig(lo), sig(hi))
    }
}

impl Figure {
    fn of(r: &CycleResult, f_traction_max: f64, f_brake_max: f64) -> Figure {
        let (t0, t1) = (r.cycle.start_s(), r.cycle.end_s());
        let kmh = |(t, v): (f64, f64)| (t, v * 3.6);
        let v_cycle = r
            .cycle
            .time_s()
            .iter()
            .copied()
            .zip(r.cycle.speed_mps().iter().copied())
            .map(kmh)
            .collect();
        let exact: Vec<(f64, f64, f64)> = band_points(&r.cycle, epa::Tolerance::default())
            .into_iter()
            .map(|(t, lo, hi)| (t, lo * 3.6, hi * 3.6))
            .collect();
        let band = clip_at_zero(&exact);
        let band_rel = exact
            .iter()
            .map(|&(t, lo, hi)| {
                let v = r.cycle.speed_at(t) * 3.6;
                (t, lo - v, hi - v)
            })
            .collect();
        let ts: Vec<f64> = r.demand_series.iter().map(|d| d.t_s).collect();
        let fs: Vec<f64> = r.demand_series.iter().map(|d| d.f_total_n).collect();
        let finite = |v: &&f64| v.is_finite();
        let (lo, hi) = r.plot.applied_range_n;
        let dmax = fs.iter().filter(finite).fold(hi, |a: f64, b| a.max(*b));
        let dmin = fs.iter().filter(finite).fold(lo, |a: f64, b| a.min(*b));
        let markers = r
            .closed_loop
            .binding
            .episodes
            .iter()
            .map(|e| (e.start_s, e.end_s, e.limit))
            .collect();
        let phases = r
            .stats
            .phases
            .iter()
            .map(|p| (p.start_s, p.end_s, p.name().to_string()))
            .collect();
        Figure {
            v_cycle,
            v_fmu: r.plot.v_fmu_kmh.clone(),
            band,
            error: r.plot.error_kmh.clone(),
            band_rel,
            demand: demand_steps(&ts, &fs),
            applied: r.plot.applied_n.clone(),
            axis: ForceAxis::new(dmin, dmax, f_traction_max, f_brake_max),
            markers,
            phases,
            t0,
            t1,
            grade: grade_steps(&r.cycle),
            samples: sample_words(&r.cycle),
        }
    }
}

/// A graded cycle's grade (%, rise over run) along its schedule: the road's slope at each
/// sample's distance, held to the next sample. Empty for a cycle without a road.
fn grade_steps(cycle: &Cycle) -> Vec<(f64, f64)> {
    let Some(road) = cycle.road() else {
        return Vec::new();
    };
    let ts = cycle.time_s();
    let grade: Vec<f64> = cycle
        .sample_distances_m()
        .iter()
        .map(|&s| 100.0 * road.theta_at(s).tan())
        .collect();
    let mut out = Vec::with_capacity(2 * ts.len());
    for i in 0..ts.len() {
        if i > 0 {
            out.push((ts[i], grade[i - 1]));
        }
        out.push((ts[i], grade[i]));
    }
    out
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(230, 110, 0);
const GREY: RGBColor = RGBColor(90, 90, 90);
const RED: RGBColor = RGBColor(200, 30, 30);
const BAND: RGBColor = RGBColor(200, 222, 240);
const PHASE_SHADE: RGBColor = RGBColor(243, 243, 236);
const MESH: RGBColor = RGBColor(228, 228, 228);
const GRADE: RGBColor = RGBColor(110, 80, 40);

/// The colour of a binding limit's markers.
fn marker_color(b: Binding) -> RGBColor {
    match b {
        Binding::Traction => RGBColor(200, 30, 30),
        Binding::Power => RGBColor(150, 40, 170),
        Binding::Brake => RGBColor(20, 140, 60),
        Binding::None => GREY,
    }
}

/// A polygon between the upper and lower edge of `(t, lo, hi)` points.
fn band_polygon(band: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    band.iter()
        .map(|&(t, _, hi)| (t, hi))
        .chain(band.iter().rev().map(|&(t, lo, _)| (t, lo)))
        .collect()
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Phase shading (alternate phases) over the chart's full height, labels at the top.
fn shade_phases(
    chart: &mut Chart,
    phases: &[(f64, f64, String)],
    y: (f64, f64),
    labels: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    for (k, (a, b, name)) in phases.iter().enumerate() {
        if k % 2 == 1 {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(*a, y.0), (*b, y.1)],
                PHASE_SHADE.filled(),
            )))?;
        }
        if labels {
            let style = TextStyle::from((FAMILY, 19).into_font()).color(&GREY);
            let at = (*a + 0.01 * (*b - *a), y.1 - 0.02 * (y.1 - y.0));
            chart.draw_series(std::iter::once(Text::new(
                name.replace('_', " "),
                at,
                style,
            )))?;
        }
    }
    Ok(())
}

/// The figure's three panels, top to bottom.
#[derive(Clone, Copy, PartialEq)]
enum Panel {
    Speed,
    Error,
    Force,
}

/// A panel over the times `t` and the values `y`, `right` px from the figure's right edge:
/// the phases shaded (labelled in the top panel) and the mesh, the time axis described under
/// the bottom panel.
fn panel<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    which: Panel,
    fig: &Figure,
    right: i32,
    t: (f64, f64),
    y: (f64, f64),
) -> Result<Chart<'a, 'b>, Box<dyn std::error::Error>> {
    let (top, bottom, x_labels, y_desc) = match which {
        Panel::Speed => (6, 0, 30, "speed (km/h)"),
        Panel::Error => (8, 0, 30, "error (km/h)"),
        Panel::Force => (6, 8, 50, "force at the wheels (N)"),
    };
    let mut chart = ChartBuilder::on(area)
        .margin_left(18)
        .margin_right(right)
        .margin_top(top)
        .margin_bottom(bottom)
        .x_label_area_size(x_labels)
        .y_label_area_size(90)
        .build_cartesian_2d(t.0..t.1, y.0..y.1)?;
    shade_phases(&mut chart, &fig.phases, y, which == Panel::Speed)?;
    let x_desc = (which == Panel::Force).then_some("time (s)");
    mesh(&mut chart, y_desc, x_desc)?;
    Ok(chart)
}

/// A polyline through `points`, `width` px wide.
fn line(
    chart: &mut Chart,
    points: impl IntoIterator<Item = (f64, f64)>,
    color: RGBColor,
    width: u32,
) -> Result<(), Box<dyn std::error::Error>> {
    chart.draw_series(LineSeries::new(points, color.stroke_width(width)))?;
    Ok(())
}

/// The EPA band of `(t, lo, hi)` points, filled.
fn fill_band(
    chart: &mut Chart,
    band: &[(f64, f64, f64)],
) -> Result<(), Box<dyn std::error::Error>> {
    chart.draw_series(std::iter::once(Polygon::new(
        band_polygon(band),
        BAND.filled(),
    )))?;
    Ok(())
}

/// A tick label: [`sig`]'s digits, to 3 significant digits, and `0` for a tick within 1e-9 of
/// the axis's span of zero (plotters' ticks are sums of steps, so its zero is `3e-20`).
fn tick(x: f64, span: f64) -> String {
    if x.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    sig3(x)
}

/// `x` to 3 significant digits, in [`sig`]'s form.
fn sig3(x: f64) -> String {
    sig(format!("{x:.2e}").parse().unwrap_or(x))
}

fn mesh(
    chart: &mut Chart,
    y_desc: &str,
    x_desc: Option<&str>,
) -> Result<(), Box<dyn std::error::Error>> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let (xs, ys) = (xr.end - xr.start, yr.end - yr.start);
    let (fx, fy) = (|x: &f64| tick(*x, xs), |y: &f64| tick(*y, ys));
    let mut m = chart.configure_mesh();
    m.y_desc(y_desc)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FAMILY, 19))
        .axis_desc_style((FAMILY, 21))
        .light_line_style(TRANSPARENT)
        .bold_line_style(MESH);
    if let Some(d) = x_desc {
        m.x_desc(d);
    }
    m.draw()?;
    Ok(())
}

fn draw_into(
    r: &CycleResult,
    fig: &Figure,
    buf: &mut [u8],
) -> Result<(), Box<dyn std::error::Error>> {
    let (t0, t1) = axis_range(fig.t0, fig.t1);
    let root = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "{}: the FMU tracking the cycle (VehicleBody.fmu, closed loop, step {} s)",
        r.key, r.closed_loop.step_s
    );
    let root = root.margin(10, 0, 0, 0).titled(&title, (FAMILY, 30))?;
    let (speed_area, rest) = root.split_vertically(520);
    let (error_area, force_area) = rest.split_vertically(280);
    let (error_legend, error_area) = error_area.split_vertically(32);
    let (speed_legend, speed_area) = speed_area.split_vertically(36);
    let (force_legend, force_area) = force_area.split_vertically(36);

    // Room at the right for a graded cycle's grade axis, in every panel so the times align.
    let right = if fig.grade.is_empty() { 18 } else { 18 + 90 };
    // Speed, km/h: the EPA band, the schedule, the FMU; phases shaded, binding marked. The
    // axis spans what the car did: a car that rolls back shows below 0.
    let speeds = || {
        fig.band
            .iter()
            .map(|b| b.2)
            .chain(fig.v_fmu.iter().map(|p| p.1))
            .filter(|v| v.is_finite())
    };
    let vmax = speeds().fold(10.0, f64::max) * 1.08;
    let vmin = fig
        .v_fmu
        .iter()
        .map(|p| p.1)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::min)
        * 1.08;
    let (vmin, vmax) = axis_range(vmin, vmax);
    let mut chart = panel(
        &speed_area,
        Panel::Speed,
        fig,
        right,
        (t0, t1),
        (vmin, vmax),
    )?;
    fill_band(&mut chart, &fig.band)?;
    line(&mut chart, fig.v_cycle.iter().copied(), BLUE, 2)?;
    line(&mut chart, fig.v_fmu.iter().copied(), ORANGE, 2)?;
    // Where a limit bound: a bar under the curves, coloured by the limit.
    let bar = (vmin, vmin + 0.025 * (vmax - vmin));
    for &(a, b, limit) in &fig.markers {
        chart.draw_series(std::iter::once(Rectangle::new(
            [(a, bar.0), (b.max(a + 0.002 * (t1 - t0)), bar.1)],
            marker_color(limit).filled(),
        )))?;
    }
    let mut entries: Vec<Entry> = vec![
        ("drive cycle (schedule)".into(), BLUE, 4, false),
        ("EPA tolerance ±2 mph within ±1 s".into(), BAND, 12, false),
        ("FMU speed, closed loop".into(), ORANGE, 4, false),
    ];
    for b in [Binding::Traction, Binding::Power, Binding::Brake] {
        if fig.markers.iter().any(|m| m.2 == b) {
            entries.push((
                format!("{} limit binding", b.name()),
                marker_color(b),
                10,
                false,
            ));
        }
    }
    // A graded cycle's grade, on its own axis at the right.
    if !fig.grade.is_empty() {
        let (glo, ghi) = fig
            .grade
            .iter()
            .fold((0.0_f64, 0.0_f64), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
        let pad = 0.1 * (ghi - glo).max(0.1);
        let (glo, ghi) = axis_range(glo - pad, ghi + pad);
        // A second chart over the same plotting area, with its labels on the right only.
        let mut grade = ChartBuilder::on(&speed_area)
            .margin_left(18 + 90)
            .margin_right(18)
            .margin_top(6)
            .x_label_area_size(30)
            .right_y_label_area_size(90)
            .build_cartesian_2d(t0..t1, glo..ghi)?;
        let span = ghi - glo;
        grade
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_desc("grade (%)")
            .y_label_formatter(&|y| tick(*y, span))
            .label_style((FAMILY, 19).into_font().color(&GRADE))
            .axis_desc_style((FAMILY, 21).into_font().color(&GRADE))
            .draw()?;
        line(&mut grade, fig.grade.iter().copied(), GRADE, 2)?;
        entries.push((
            "grade along the schedule (right axis)".into(),
            GRADE,
            4,
            false,
        ));
    }
    legend_row(&speed_legend, &entries)?;

    // Speed error, km/h: the axis scales to the error; the EPA band, taken relative to the
    // schedule, is drawn when the error comes near it (within a quarter of its narrowest
    // half-width), and otherwise named in the legend as off the axis.
    let emax = fig
        .error
        .iter()
        .map(|p| p.1.abs())
        .filter(|e| e.is_finite())
        .fold(0.0, f64::max);
    let band_half = fig
        .band_rel
        .iter()
        .map(|&(_, lo, hi)| (-lo).min(hi))
        .filter(|x| x.is_finite())
        .fold(f64::INFINITY, f64::min);
    let band_fits = emax >= 0.25 * band_half;
    let e = if band_fits { emax.max(band_half) } else { emax } * 1.1;
    let (elo, ehi) = axis_range(-e, e);
    let mut chart = panel(&error_area, Panel::Error, fig, right, (t0, t1), (elo, ehi))?;
    if band_fits {
        let clipped: Vec<(f64, f64, f64)> = fig
            .band_rel
            .iter()
            .map(|&(t, lo, hi)| (t, lo.clamp(elo, ehi), hi.clamp(elo, ehi)))
            .collect();
        fill_band(&mut chart, &clipped)?;
    }
    line(&mut chart, vec![(t0, 0.0), (t1, 0.0)], GREY, 1)?;
    line(&mut chart, fig.error.iter().copied(), ORANGE, 2)?;
    let cl = &r.closed_loop;
    let n_viol = cl.epa.violations.len();
    legend_row(
        &error_legend,
        &[
            (
                format!(
                    "speed error v − v_cycle: RMS {} km/h, max {} km/h at {} s",
                    sig3(cl.rms_error_kmh),
                    sig3(cl.max_error_kmh),
                    crate::fmt_t(cl.max_error_t_s)
                ),
                ORANGE,
                4,
                false,
            ),
            (
                if band_fits {
                    format!(
                        "EPA tolerance relative to the schedule ({n_viol} excursion{})",
                        if n_viol == 1 { "" } else { "s" }
                    )
                } else {
                    format!(
                        "EPA tolerance (±{} km/h and wider) off the axis",
                        sig3(band_half)
                    )
                },
                BAND,
                12,
                false,
            ),
        ],
    )?;

    // Force, N: positive traction, negative brake.
    let ax = &fig.axis;
    let mut chart = panel(
        &force_area,
        Panel::Force,
        fig,
        right,
        (t0, t1),
        (ax.lo, ax.hi),
    )?;
    line(&mut chart, vec![(t0, 0.0), (t1, 0.0)], GREY, 1)?;
    line(&mut chart, fig.demand.iter().copied(), BLUE, 2)?;
    line(&mut chart, fig.applied.iter().copied(), ORANGE, 1)?;
    for (y, _) in &ax.shown {
        chart.draw_series(DashedLineSeries::new(
            vec![(t0, *y), (t1, *y)],
            14,
            8,
            RED.stroke_width(3),
        ))?;
    }
    // Binding markers on the force curve: a triangle at the start of each stretch, at the
    // force the closed loop applied there.
    let applied_at = |t: f64| {
        let k = r.trace.t.partition_point(|&x| x < t).min(r.trace.len() - 1);
        let o = &r.trace.out[k];
        o.f_traction_applied - o.f_brake_applied
    };
    for &(a, _, limit) in &fig.markers {
        chart.draw_series(std::iter::once(TriangleMarker::new(
            (a, applied_at(a)),
            9,
            marker_color(limit).filled(),
        )))?;
    }
    for (k, n) in ax.notes.iter().enumerate() {
        let y = if n.contains("below") {
            ax.lo + (0.05 + 0.08 * k as f64) * (ax.hi - ax.lo)
        } else {
            ax.hi - (0.04 + 0.08 * k as f64) * (ax.hi - ax.lo)
        };
        chart.draw_series(std::iter::once(Text::new(
            n.clone(),
            (t0 + 0.01 * (t1 - t0), y),
            TextStyle::from((FAMILY, 19).into_font()).color(&RED),
        )))?;
    }
    let mut entries: Vec<Entry> = vec![
        (
            format!(
                "demand, paper's method ({}, held over each interval)",
                fig.samples
            ),
            BLUE,
            3,
            false,
        ),
        (
            "applied F_traction − F_brake, closed loop".into(),
            ORANGE,
            3,
            false,
        ),
    ];
    if !ax.shown.is_empty() {
        let labels: Vec<&str> = ax.shown.iter().map(|(_, l)| l.as_str()).collect();
        entries.push((labels.join(", "), RED, 3, true));
    }
    legend_row(&force_legend, &entries)?;
    root.present()?;
    Ok(())
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_parses() {
        assert!(plotters::style::register_font("test-font", FontStyle::Normal, FONT).is_ok());
    }

    #[test]
    fn demand_is_a_staircase_held_over_the_interval_ending_at_each_sample() {
        let s = demand_steps(&[0.0, 1.0, 2.0], &[0.0, 5.0, -3.0]);
        assert_eq!(
            s,
            [(0.0, 0.0), (0.0, 5.0), (1.0, 5.0), (1.0, -3.0), (2.0, -3.0)]
        );
    }

    /// Between the drawn points the band is linear (to 1e-6 m/s): checked against `epa::band`
    /// itself at points in between.
    #[test]
    fn band_points_draw_the_band_exactly() {
        let c = Cycle::builtin("udds").unwrap();
        let tol = epa::Tolerance::default();
        let pts = band_points(&c, tol);
        assert!(pts.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(pts.len() < 20 * c.len(), "{} points", pts.len());
        for w in pts.windows(2).step_by(3) {
            let (a, b) = (w[0], w[1]);
            for f in [0.25, 0.5, 0.8] {
                let t = a.0 + f * (b.0 - a.0);
                let (lo, hi) = epa::band(&c, t, tol);
                let (lo_l, hi_l) = (a.1 + f * (b.1 - a.1), a.2 + f * (b.2 - a.2));
                assert!((lo - lo_l).abs() < 1e-6, "t = {t}: {lo} vs {lo_l}");
                assert!((hi - hi_l).abs() < 1e-6, "t = {t}: {hi} vs {hi_l}");
            }
        }
    }

    #[test]
    fn the_band_cut_at_zero_keeps_its_crossings() {
        let b = clip_at_zero(&[(0.0, -1.0, 1.0), (2.0, 1.0, 3.0)]);
        assert_eq!(b, [(0.0, 0.0, 1.0), (1.0, 0.0, 2.0), (2.0, 1.0, 3.0)]);
    }

    /// Every range plotters gets is one its tick search ends on: finite, ordered, and wide
    /// enough for distinct ticks (an infinite or ulp-narrow range made it loop for ever).
    #[test]
    fn axis_ranges_are_finite_and_wide_enough() {
        let cases = [
            (0.0, 0.0),
            (-0.0, 0.0),
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::NAN, 3.0),
            (-f64::MAX, f64::MAX),
            (1e20, 1e20 + 1e5),
            (1e15, 1e15 + 1.0),
            (5.0, -5.0),
            (1e-300, 2e-300),
        ];
        for (lo, hi) in cases {
            let (a, b) = axis_range(lo, hi);
            assert!(
                a.is_finite() && b.is_finite() && (b - a).is_finite(),
                "{lo}, {hi}"
            );
            assert!(
                b - a >= 1e-9 * a.abs().max(b.abs()) && b - a >= 1e-12,
                "{lo}, {hi}"
            );
        }
        assert_eq!(axis_range(-3.0, 5.0), (-3.0, 5.0), "a sane range is kept");
        // The force axis of a car that needs 1e308 N, and of one that never brakes.
        let ax = ForceAxis::new(-1e308, f64::MAX, 2500.0, 7460.0);
        assert!(ax.lo.is_finite() && ax.hi.is_finite() && (ax.hi - ax.lo).is_finite());
        let ax = ForceAxis::new(0.0, 1581.3, 2500.0, 7460.0);
        assert_eq!(ax.notes.len(), 2, "{ax:?}");
        assert!(ax.notes.iter().all(|n| !n.contains("-0")), "{ax:?}");
        assert!(
            ax.notes[1].contains("no force is drawn on that side"),
            "{ax:?}"
        );
    }

    #[test]
    fn the_legend_names_the_real_sample_rate() {
        let c = |ts: &[f64]| Cycle::new("c", ts.to_vec(), vec![0.0; ts.len()], None).unwrap();
        assert_eq!(sample_words(&c(&[0.0, 1.0, 2.0])), "1 Hz samples");
        assert_eq!(
            sample_words(&c(&[0.0, 0.1, 0.2, 0.30000000000000004])),
            "10 Hz samples"
        );
        assert_eq!(sample_words(&c(&[0.0, 2.0, 4.0])), "samples every 2 s");
        assert_eq!(
            sample_words(&c(&[0.0, 0.5, 2.5])),
            "samples every 0.5 to 2 s"
        );
        assert_eq!(tick(3.3525e-20, 300.0), "0");
        assert_eq!(tick(1.2345e-4, 3e-4), "0.000123");
    }

    #[test]
    fn a_far_limit_is_noted_not_drawn() {
        // UDDS-like: demand from −3300 N to +2510 N against 2500 N / 7460 N.
        let ax = ForceAxis::new(-3300.0, 2510.0, 2500.0, 7460.0);
        assert_eq!(ax.shown.len(), 1, "{ax:?}");
        assert_eq!(ax.shown[0].0, 2500.0);
        assert!(ax.lo > -3300.0 * 1.15 && ax.lo < -3300.0, "{ax:?}");
        assert_eq!(ax.notes.len(), 1);
        assert!(ax.notes[0].contains("7460") && ax.notes[0].contains("below"));
        // Both within reach: both drawn, the axis spans them.
        let ax = ForceAxis::new(-7000.0, 2400.0, 2500.0, 7460.0);
        assert_eq!(ax.shown.len(), 2);
        assert!(ax.notes.is_empty() && ax.lo < -7460.0 && ax.hi > 2500.0);
    }
}
