//! Figures like the paper's Figs. 9 to 11: the speed (cycle vs the FMU in closed loop) over the
//! force (the paper's demand and the force the closed loop applied, with the measured limits).
//!
//! Drawn with `plotters` into an RGB buffer and encoded with `png`, both pure Rust; the text is
//! DejaVu Sans (`font/DejaVuSans.ttf`, Debian's `fonts-dejavu-core`, licence in `font/LICENSE`),
//! embedded in the binary, so no system library or font is needed. Long traces are reduced to
//! their min/max envelope per pixel column, which keeps every peak visible.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use super::{CycleResult, VerifyError};

static FONT: &[u8] = include_bytes!("font/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Image size, px.
pub const SIZE: (u32, u32) = (1600, 1000);

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid (tested); a failure would only lose the text.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// The min/max envelope of `(x, y)` (x increasing) in `buckets` equal columns over `[x0, x1]`:
/// per column its first point, its minimum and maximum (in time order) and its last point.
pub fn envelope(xs: &[f64], ys: &[f64], x0: f64, x1: f64, buckets: usize) -> Vec<(f64, f64)> {
    if xs.len() <= 4 * buckets || x1 <= x0 {
        return xs.iter().copied().zip(ys.iter().copied()).collect();
    }
    let width = (x1 - x0) / buckets as f64;
    let mut out = Vec::with_capacity(4 * buckets + 4);
    let mut i = 0;
    while i < xs.len() {
        let b = (((xs[i] - x0) / width) as usize).min(buckets - 1);
        let start = i;
        let (mut lo, mut hi) = (i, i);
        while i < xs.len() && (((xs[i] - x0) / width) as usize).min(buckets - 1) == b {
            if ys[i] < ys[lo] {
                lo = i;
            }
            if ys[i] > ys[hi] {
                hi = i;
            }
            i += 1;
        }
        let last = i - 1;
        let mut idx = [start, lo, hi, last];
        idx.sort_unstable();
        let mut prev = usize::MAX;
        for j in idx {
            if j != prev {
                out.push((xs[j], ys[j]));
                prev = j;
            }
        }
    }
    out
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
    draw_into(r, f_traction_max, f_brake_max, &mut buf).map_err(|e| err(path, e))?;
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

fn draw_into(
    r: &CycleResult,
    f_traction_max: f64,
    f_brake_max: f64,
    buf: &mut [u8],
) -> Result<(), Box<dyn std::error::Error>> {
    let tr = &r.trace;
    let (t0, t1) = (r.cycle.start_s(), r.cycle.end_s());
    let cols = 1400;
    let root = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "{}: plant response in tracking the cycle (VehicleBody.fmu, closed loop, step {} s)",
        r.key, r.closed_loop.step_s
    );
    let root = root.margin(10, 0, 0, 0).titled(&title, (FAMILY, 30))?;
    let (upper, lower) = root.split_vertically(450);
    let (upper_legend, upper) = upper.split_vertically(36);
    let (lower_legend, lower) = lower.split_vertically(36);

    // Speed, km/h.
    let v_cycle: Vec<f64> = r.cycle.speed_mps().iter().map(|v| v * 3.6).collect();
    let v_fmu: Vec<f64> = tr.out.iter().map(|o| o.v * 3.6).collect();
    let vmax = v_cycle
        .iter()
        .chain(&v_fmu)
        .copied()
        .filter(|v| v.is_finite())
        .fold(10.0, f64::max);
    let mut chart = ChartBuilder::on(&upper)
        .margin(18)
        .x_label_area_size(55)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, 0.0..vmax * 1.05)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("speed (km/h)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style((FAMILY, 20))
        .axis_desc_style((FAMILY, 22))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let blue = RGBColor(31, 119, 180);
    let orange = RGBColor(230, 110, 0);
    chart.draw_series(LineSeries::new(
        r.cycle
            .time_s()
            .iter()
            .copied()
            .zip(v_cycle.iter().copied()),
        blue.stroke_width(3),
    ))?;
    chart.draw_series(LineSeries::new(
        envelope(&tr.t, &v_fmu, t0, t1, cols),
        orange.stroke_width(2),
    ))?;
    legend_row(
        &upper_legend,
        &[
            ("drive cycle (schedule)".into(), blue, 4, false),
            ("FMU speed, closed loop".into(), orange, 3, false),
        ],
    )?;

    // Force, N: positive traction, negative brake.
    let f_demand: Vec<f64> = r.demand_series.iter().map(|d| d.f_total_n).collect();
    let t_demand: Vec<f64> = r.demand_series.iter().map(|d| d.t_s).collect();
    let f_applied: Vec<f64> = tr
        .out
        .iter()
        .map(|o| o.f_traction_applied - o.f_brake_applied)
        .collect();
    let finite = |v: &f64| v.is_finite();
    let fmax = f_demand
        .iter()
        .chain(&f_applied)
        .copied()
        .filter(finite)
        .fold(f_traction_max, f64::max);
    let fmin = f_demand
        .iter()
        .chain(&f_applied)
        .copied()
        .filter(finite)
        .fold(-f_brake_max, f64::min);
    let pad = 0.08 * (fmax - fmin).max(1.0);
    let mut chart = ChartBuilder::on(&lower)
        .margin(18)
        .x_label_area_size(55)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, (fmin - pad)..(fmax + pad))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("force at the wheels (N)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style((FAMILY, 20))
        .axis_desc_style((FAMILY, 22))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let grey = RGBColor(90, 90, 90);
    let red = RGBColor(200, 30, 30);
    chart.draw_series(LineSeries::new(
        t_demand.iter().copied().zip(f_demand.iter().copied()),
        blue.stroke_width(2),
    ))?;
    chart.draw_series(LineSeries::new(
        envelope(&tr.t, &f_applied, t0, t1, cols),
        orange.stroke_width(1),
    ))?;
    let limit_line =
        |y: f64| DashedLineSeries::new(vec![(t0, y), (t1, y)], 14, 8, red.stroke_width(3));
    chart.draw_series(limit_line(f_traction_max))?;
    chart.draw_series(limit_line(-f_brake_max))?;
    chart.draw_series(LineSeries::new(
        vec![(t0, 0.0), (t1, 0.0)],
        grey.stroke_width(1),
    ))?;
    legend_row(
        &lower_legend,
        &[
            (
                "demand, paper's method (1 Hz samples)".into(),
                blue,
                3,
                false,
            ),
            (
                "applied F_traction − F_brake, closed loop".into(),
                orange,
                3,
                false,
            ),
            (
                format!("limits +{f_traction_max:.0} N / −{f_brake_max:.0} N"),
                red,
                3,
                true,
            ),
        ],
    )?;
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
    fn envelope_keeps_the_extremes() {
        let xs: Vec<f64> = (0..10_000).map(|i| i as f64 * 0.01).collect();
        let mut ys = vec![0.0; xs.len()];
        ys[5_000] = 9.0;
        ys[7_001] = -3.0;
        let e = envelope(&xs, &ys, 0.0, 100.0, 100);
        assert!(e.len() <= 400);
        assert!(e.contains(&(50.0, 9.0)));
        assert!(e.iter().any(|&(_, y)| y == -3.0));
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
