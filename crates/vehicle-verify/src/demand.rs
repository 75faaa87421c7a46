//! The force demand of a drive cycle (the paper's Fig. 8 method), computed exactly.
//!
//! The paper rearranges Eq. 1 so that the drive cycle's acceleration is the input and the force
//! the wheels must deliver is the output:
//!
//! ```text
//! F(t) = (m + m_rot) a(t) + F_roll + F1 v + F_aero(v) + F_slope
//! F_roll  = Cr m g cos θ          (Eq. 3; only while moving, see below)
//! F_aero  = ½ ρ_a C_d A_f v²      (Eq. 4, still air)
//! F_slope = m g sin θ             (Eq. 2; θ = 0 by default, positive uphill)
//! ```
//!
//! `m_rot` and `F1` (issue 15) are 0 in the paper's model. On a cycle with a grade column
//! ([`drive_cycles::Road`]) θ is the road's slope on each interval (the road is indexed by the
//! cycle's distance, one slope per interval), instead of the constant `theta_rad`; `F_slope` and
//! `F_roll` are then constant on each interval, so everything below still holds interval by
//! interval. The linear term keeps `F` increasing and `P` convex in `v ≥ 0`, so the extremes
//! stay at the endpoints; the interior brake-power minimum is the root of
//! `c + 2 F1 v + 3 k v² = 0`.
//!
//! Its positive part is the traction demand, its negative part (as a magnitude) the brake demand;
//! the peaks are compared with the measured limits ([`Limits`]: 2500 N traction on the chassis
//! dynamometer, 7460 N on the brake tester, 92.5 kW ≈ 124 hp wheel power).
//!
//! # The cycle as a linear interpolant
//! Simulink reads a drive-cycle table as its linear interpolant and differentiates it. So do we,
//! exactly: on each interval `[t0, t1]` the acceleration `a = (v1 − v0)/(t1 − t0)` is constant (the
//! exact derivative of the interpolant) and `v(t)` is linear, `v ≥ 0`. The acceleration jumps at
//! the samples, so `F` is piecewise continuous; the peaks below are taken over every interval
//! *closed*, i.e. over both one-sided limits at each sample, not only over values at samples.
//!
//! # Why the extremes are at interval endpoints
//! On one interval `F = c + k v²` with the constants `c = m a + F_roll + F_slope` and
//! `k = ½ ρ_a C_d A_f ≥ 0`.
//! - **Force.** `dF/dv = 2 k v ≥ 0` for `v ≥ 0`, so `F` is non-decreasing in `v`; and `v` is linear,
//!   hence monotone, in `t`. So `F` is monotone in `t` on the interval: its maximum *and* its
//!   minimum are at endpoints (the max at the endpoint with the larger `v`, the min at the smaller).
//!   Peak traction `max(F, 0)` and peak brake `max(−F, 0)` follow.
//! - **Traction power** `P = F v = c v + k v³`. `dP/dv = c + 3 k v²`. If `c ≥ 0`, `P` increases with
//!   `v ≥ 0`, so its maximum is at the larger-`v` endpoint. If `c < 0`, `dP/dv` is negative below
//!   `v* = √(−c / 3k)` and positive above: `P` falls, then rises, so again its maximum on any
//!   `v`-range is at one of the range's ends. (Equivalently `d²P/dv² = 6 k v ≥ 0`: `P` is convex in
//!   `v`, hence in `t`, and a convex function's maximum on a closed interval is at an endpoint.)
//!   As `v ≥ 0`, traction power `max(F, 0)·v = max(P, 0)` peaks there too.
//! - **Brake power** `max(−P, 0)`, the minimum of `P`, is the one extreme that can be *inside* an
//!   interval: at `v*` when `c < 0`, `k > 0` and `v*` lies strictly between `v0` and `v1`, with
//!   `P(v*) = (2c/3) v*`. It is computed there, at `t* = t0 + (v* − v0)/a`.
//!
//! So every peak is computed from the interval endpoints using the interval's slope (plus `v*` for
//! brake power); nothing is sampled.
//!
//! # Standing still
//! When `v = 0` and `a = 0` (an interval with zero speed at both ends) the car stands and needs no
//! force: rolling resistance exists only while the wheels roll, there is no drag, and on a slope
//! the car is held by its brakes as static friction (the model's standstill rule), a reaction and
//! not a traction or braking demand. So `F = 0` and every component is 0 there. An interval that
//! leaves or reaches a stop is moving everywhere inside it, so its endpoint at `v = 0` carries the
//! one-sided limit `m a + F_roll + F_slope` (starting needs `F_roll` overcome; a stop is helped by it).
//!
//! # Series
//! [`series`] gives one [`DemandSample`] per cycle sample for plots and CSV. At sample `i ≥ 1` it
//! uses the slope of the interval *ending* at `i` (a backward difference, what a derivative block
//! sees), at sample 0 that of the first interval. That is the left-hand limit of `F` at each
//! sample, so the series' maxima can be below the exact [`DemandSummary`] peaks (which also see the
//! right-hand limits and, for brake power, interior points), never above.

use std::fmt;
use std::io::{self, Write};

use serde::Serialize;

use drive_cycles::Cycle;
use vehicle_physics::{Limits, Params, RoadLoad};

/// The demand at one cycle sample (see the [module documentation](self) for the slope used).
///
/// Always `f_total_n = m a + f_roll_n + f_aero_n + f_slope_n`,
/// `f_total_n = f_traction_n − f_brake_n` with at most one of the two non-zero, and
/// `power_w = f_total_n · v_mps`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DemandSample {
    /// Time, s.
    pub t_s: f64,
    /// Speed, m/s.
    pub v_mps: f64,
    /// Acceleration (slope of the interval ending here), m/s².
    pub a_mps2: f64,
    /// Net force the wheels must deliver, N (positive forward).
    pub f_total_n: f64,
    /// `max(F, 0)`, N.
    pub f_traction_n: f64,
    /// `max(−F, 0)`, N (a magnitude).
    pub f_brake_n: f64,
    /// Aerodynamic drag, N.
    pub f_aero_n: f64,
    /// Rolling resistance, N (0 at standstill).
    pub f_roll_n: f64,
    /// Slope force `m g sin θ`, N (0 at standstill).
    pub f_slope_n: f64,
    /// `F · v`, W: positive is traction power, negative braking power.
    pub power_w: f64,
}

impl DemandSample {
    /// The header line [`write_series_csv`] writes.
    pub const CSV_HEADER: &'static str =
        "time_s,v_mps,a_mps2,F_total_N,F_traction_N,F_brake_N,F_aero_N,F_roll_N,F_slope_N,power_W";
}

/// The peaks of a cycle's demand, read two ways (see the [module documentation](self)):
///
/// - **exact** (`peak_*`): over the continuous interpolant, both one-sided limits at every sample
///   and, for brake power, interior points;
/// - **at the samples** (`peak_*_sample`): the paper's method, the backward difference at each
///   1 Hz sample, as a Simulink Derivative block on the table sees it ([`series`]'s maxima).
///
/// The sample reading is never above the exact one. Peaks are magnitudes ≥ 0; a peak that is never
/// reached (a cycle that never needs traction, say) is 0 at the cycle's start time. Ties go to the
/// earliest time. Serialized with the unit in the key (`peak_traction_N`), as in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DemandSummary {
    /// The cycle's name.
    #[serde(skip)]
    pub cycle: String,
    /// Road slope used, rad (the constant one; a graded cycle's road is in `road_theta_*`).
    pub theta_rad: f64,
    /// A graded cycle's steepest descent along the road, rad (absent without a grade column).
    #[serde(rename = "road_theta_min_rad", skip_serializing_if = "Option::is_none")]
    pub road_theta_min_rad: Option<f64>,
    /// A graded cycle's steepest climb, rad.
    #[serde(rename = "road_theta_max_rad", skip_serializing_if = "Option::is_none")]
    pub road_theta_max_rad: Option<f64>,
    /// Rolling resistance while moving, `Cr m g cos θ`, N (on a graded road: on its steepest
    /// climb).
    #[serde(rename = "rolling_resistance_N")]
    pub f_roll_n: f64,
    /// Slope force while moving, `m g sin θ`, N (on a graded road: on its steepest climb).
    #[serde(rename = "slope_force_N")]
    pub f_slope_n: f64,
    /// Largest traction force, N.
    #[serde(rename = "peak_traction_N")]
    pub peak_traction_n: f64,
    /// Its time, s.
    pub peak_traction_t_s: f64,
    /// Largest traction force at a sample (backward difference), N.
    #[serde(rename = "peak_traction_sample_N")]
    pub peak_traction_sample_n: f64,
    /// Its time, s.
    pub peak_traction_sample_t_s: f64,
    /// Largest brake force (magnitude), N.
    #[serde(rename = "peak_brake_N")]
    pub peak_brake_n: f64,
    /// Its time, s.
    pub peak_brake_t_s: f64,
    /// Largest brake force at a sample, N.
    #[serde(rename = "peak_brake_sample_N")]
    pub peak_brake_sample_n: f64,
    /// Its time, s.
    pub peak_brake_sample_t_s: f64,
    /// Largest traction power `max(F, 0)·v`, W.
    #[serde(rename = "peak_power_W")]
    pub peak_power_w: f64,
    /// Its time, s.
    pub peak_power_t_s: f64,
    /// Largest traction power at a sample, W.
    #[serde(rename = "peak_power_sample_W")]
    pub peak_power_sample_w: f64,
    /// Its time, s.
    pub peak_power_sample_t_s: f64,
    /// Largest braking power `max(−F, 0)·v`, W (may be inside an interval).
    #[serde(rename = "peak_brake_power_W")]
    pub peak_brake_power_w: f64,
    /// Its time, s.
    pub peak_brake_power_t_s: f64,
}

/// A running maximum that keeps the earliest time of its value.
#[derive(Clone, Copy)]
struct Peak {
    value: f64,
    t: f64,
}

impl Peak {
    #[inline]
    fn offer(&mut self, value: f64, t: f64) {
        // A NaN (bad parameters) propagates to the result instead of being silently skipped.
        if value > self.value || (value.is_nan() && !self.value.is_nan()) {
            self.value = value;
            self.t = t;
        }
    }
}

/// The road load on interval `i` of `cycle` (from sample i to i + 1): at the road's slope there
/// if the cycle is graded, else at `theta_rad`.
fn interval_load<'a>(
    cycle: &'a Cycle,
    params: &'a Params,
    theta_rad: f64,
) -> impl Fn(usize) -> RoadLoad + 'a {
    let flat = RoadLoad::new(params, theta_rad);
    let road = cycle.road();
    move |i| road.map_or(flat, |r| RoadLoad::new(params, r.theta_rad()[i]))
}

/// The exact demand peaks of `cycle` for the vehicle `params` on a road of slope `theta_rad`.
/// Allocation-free but for the name; O(samples).
pub fn summarize(cycle: &Cycle, params: &Params, theta_rad: f64) -> DemandSummary {
    let load = interval_load(cycle, params, theta_rad);
    let m = params.inertial_mass();
    let lin = params.f1;
    let (ts, vs) = (cycle.time_s(), cycle.speed_mps());
    let t_start = ts[0];
    let zero = Peak {
        value: 0.0,
        t: t_start,
    };
    let (mut trac, mut brake, mut power, mut brake_power) = (zero, zero, zero, zero);
    let (mut trac_s, mut brake_s, mut power_s) = (zero, zero, zero);
    for i in 1..ts.len() {
        let (t0, t1, v0, v1) = (ts[i - 1], ts[i], vs[i - 1], vs[i]);
        if v0 == 0.0 && v1 == 0.0 {
            continue; // standing: F = 0, which no peak (all start at 0) is below
        }
        let co = load(i - 1);
        let a = (v1 - v0) / (t1 - t0);
        let c = m * a + co.roll_n + co.slope_n;
        let f0 = c + co.drag_k * v0 * v0;
        let f1 = c + co.drag_k * v1 * v1;
        // The linear term only when there is one, so that the paper's model keeps its bits.
        let (f0, f1) = if lin != 0.0 {
            (f0 + lin * v0, f1 + lin * v1)
        } else {
            (f0, f1)
        };
        let (p0, p1) = (f0 * v0, f1 * v1);
        // The samples' reading: sample i sees the interval ending at it (its left-hand limit
        // f1), sample 0 the first interval (f0), exactly as `series` computes them.
        if i == 1 {
            trac_s.offer(f0, t0);
            brake_s.offer(-f0, t0);
            power_s.offer(p0, t0);
        }
        trac_s.offer(f1, t1);
        brake_s.offer(-f1, t1);
        power_s.offer(p1, t1);
        trac.offer(f0, t0);
        trac.offer(f1, t1);
        brake.offer(-f0, t0);
        brake.offer(-f1, t1);
        power.offer(p0, t0);
        power.offer(p1, t1);
        brake_power.offer(-p0, t0);
        brake_power.offer(-p1, t1);
        if c < 0.0 && lin == 0.0 && co.drag_k > 0.0 {
            let v_star = (-c / (3.0 * co.drag_k)).sqrt();
            if v_star > v0.min(v1) && v_star < v0.max(v1) {
                let p_star = (2.0 / 3.0) * c * v_star;
                brake_power.offer(-p_star, t0 + (v_star - v0) / a);
            }
        } else if c < 0.0 && (lin > 0.0 || co.drag_k > 0.0) {
            // The root of dP/dv = c + 2 F1 v + 3 k v² (k = 0: -c / (2 F1)), in the form that
            // does not cancel.
            let k = co.drag_k;
            let v_star = -2.0 * c / (2.0 * lin + (4.0 * lin * lin - 12.0 * k * c).sqrt());
            if v_star > v0.min(v1) && v_star < v0.max(v1) {
                let p_star = c * v_star + lin * v_star * v_star + k * v_star * v_star * v_star;
                brake_power.offer(-p_star, t0 + (v_star - v0) / a);
            }
        }
    }
    let extremes = cycle.road().map(|r| r.extremes());
    let steepest = extremes.map_or(RoadLoad::new(params, theta_rad), |(_, hi)| {
        RoadLoad::new(params, hi)
    });
    DemandSummary {
        cycle: cycle.name().to_string(),
        theta_rad,
        road_theta_min_rad: extremes.map(|e| e.0),
        road_theta_max_rad: extremes.map(|e| e.1),
        f_roll_n: steepest.roll_n,
        f_slope_n: steepest.slope_n,
        peak_traction_n: trac.value,
        peak_traction_t_s: trac.t,
        peak_traction_sample_n: trac_s.value,
        peak_traction_sample_t_s: trac_s.t,
        peak_brake_n: brake.value,
        peak_brake_t_s: brake.t,
        peak_brake_sample_n: brake_s.value,
        peak_brake_sample_t_s: brake_s.t,
        peak_power_w: power.value,
        peak_power_t_s: power.t,
        peak_power_sample_w: power_s.value,
        peak_power_sample_t_s: power_s.t,
        peak_brake_power_w: brake_power.value,
        peak_brake_power_t_s: brake_power.t,
    }
}

/// The per-sample demand of `cycle`, one [`DemandSample`] per sample.
pub fn series(cycle: &Cycle, params: &Params, theta_rad: f64) -> Vec<DemandSample> {
    let mut out = Vec::new();
    series_into(cycle, params, theta_rad, &mut out);
    out
}

/// [`series`] into a reused buffer (cleared first): no allocation once `out` is large enough.
pub fn series_into(cycle: &Cycle, params: &Params, theta_rad: f64, out: &mut Vec<DemandSample>) {
    let load = interval_load(cycle, params, theta_rad);
    let m = params.inertial_mass();
    let lin = params.f1;
    let (ts, vs) = (cycle.time_s(), cycle.speed_mps());
    out.clear();
    out.reserve(ts.len());
    let slope = |i: usize| (vs[i] - vs[i - 1]) / (ts[i] - ts[i - 1]);
    out.extend((0..ts.len()).map(|i| {
        let v = vs[i];
        let a = slope(i.max(1));
        // The interval ending at sample i (the first one at sample 0), as for the slope.
        let co = load(i.max(1) - 1);
        let moving = v != 0.0 || a != 0.0;
        let (f_roll_n, f_slope_n) = if moving {
            (co.roll_n, co.slope_n)
        } else {
            (0.0, 0.0)
        };
        let f_aero_n = co.drag_k * v * v;
        let f_total_n = if moving {
            // In `summarize`'s order, so that the two readings agree bit for bit; the linear
            // term F1 v (only when there is one) is in the total, not in a column of its own.
            let f = m * a + f_roll_n + f_slope_n + f_aero_n;
            if lin != 0.0 { f + lin * v } else { f }
        } else {
            0.0
        };
        DemandSample {
            t_s: ts[i],
            v_mps: v,
            a_mps2: a,
            f_total_n,
            f_traction_n: f_total_n.max(0.0),
            f_brake_n: (-f_total_n).max(0.0),
            f_aero_n,
            f_roll_n,
            f_slope_n,
            power_w: f_total_n * v,
        }
    }));
}

/// Writes a series as CSV with the header [`DemandSample::CSV_HEADER`].
pub fn write_series_csv<W: Write>(mut w: W, series: &[DemandSample]) -> io::Result<()> {
    writeln!(w, "{}", DemandSample::CSV_HEADER)?;
    for s in series {
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{}",
            s.t_s,
            s.v_mps,
            s.a_mps2,
            s.f_total_n,
            s.f_traction_n,
            s.f_brake_n,
            s.f_aero_n,
            s.f_roll_n,
            s.f_slope_n,
            s.power_w
        )?;
    }
    Ok(())
}

/// Which limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitKind {
    /// [`Limits::f_traction_max`].
    Traction,
    /// [`Limits::f_brake_max`].
    Brake,
    /// [`Limits::p_traction_max`].
    Power,
}

impl LimitKind {
    /// `traction`, `brake`, `power`, as in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            LimitKind::Traction => "traction",
            LimitKind::Brake => "brake",
            LimitKind::Power => "power",
        }
    }
}

/// A peak above its limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Exceedance {
    /// Which limit.
    pub kind: LimitKind,
    /// The peak (N or W).
    pub value: f64,
    /// The limit (N or W).
    pub limit: f64,
    /// When, s.
    pub t_s: f64,
}

impl fmt::Display for Exceedance {
    /// E.g. `peak traction 4987 N exceeds the 2500 N limit at t = 187 s`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (what, unit, scale) = match self.kind {
            LimitKind::Traction => ("peak traction", "N", 1.0),
            LimitKind::Brake => ("peak brake force", "N", 1.0),
            LimitKind::Power => ("peak traction power", "kW", 1e-3),
        };
        let base = if self.kind == LimitKind::Power { 1 } else { 0 };
        let (value, limit) = distinct(self.value * scale, self.limit * scale, base);
        write!(
            f,
            "{what} {value} {unit} exceeds the {limit} {unit} limit at t = {} s",
            fmt_t(self.t_s)
        )
    }
}

/// `value` and `limit` printed with at least `decimals` decimals, more if needed to tell them
/// apart (2500.4 N is not "2500 N exceeds the 2500 N limit").
fn distinct(value: f64, limit: f64, decimals: usize) -> (String, String) {
    let mut d = decimals;
    loop {
        let (v, l) = (format!("{value:.d$}"), format!("{limit:.d$}"));
        if v != l || d >= decimals + 6 {
            return (v, format!("{limit:.decimals$}"));
        }
        d += 1;
    }
}

/// Whole seconds without decimals, others to 0.01 s.
fn fmt_t(t: f64) -> String {
    if (t - t.round()).abs() < 1e-9 {
        format!("{t:.0}")
    } else {
        format!("{t:.2}")
    }
}

/// Whether a cycle's demand stays within the limits, and why not.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// The cycle's name.
    pub cycle: String,
    /// True if every peak is finite and at or below its limit.
    pub pass: bool,
    /// The peaks above their limits.
    pub exceedances: Vec<Exceedance>,
    /// Human-readable reasons for a failure (empty on a pass): one per exceedance, plus notes
    /// (rolling resistance alone above the traction limit; non-finite peaks).
    pub reasons: Vec<String>,
    /// One line per quantity, `peak traction 2392 N (limit 2500 N) at t = 7 s`, pass or fail.
    pub details: Vec<String>,
}

/// The verdict on a cycle's demand against `limits`. A peak equal to its limit passes.
pub fn check(limits: &Limits, s: &DemandSummary) -> Verdict {
    let mut exceedances = Vec::new();
    let mut reasons = Vec::new();
    let mut details = Vec::new();
    let checks = [
        (
            LimitKind::Traction,
            "peak traction",
            s.peak_traction_n,
            limits.f_traction_max,
            s.peak_traction_t_s,
        ),
        (
            LimitKind::Brake,
            "peak brake force",
            s.peak_brake_n,
            limits.f_brake_max,
            s.peak_brake_t_s,
        ),
        (
            LimitKind::Power,
            "peak traction power",
            s.peak_power_w,
            limits.p_traction_max,
            s.peak_power_t_s,
        ),
    ];
    for (kind, what, value, limit, t_s) in checks {
        let (unit, scale, dec) = if kind == LimitKind::Power {
            ("kW", 1e-3, 1)
        } else {
            ("N", 1.0, 0)
        };
        details.push(format!(
            "{what} {:.dec$} {unit} (limit {:.dec$} {unit}) at t = {} s",
            value * scale,
            limit * scale,
            fmt_t(t_s)
        ));
        if !value.is_finite() {
            reasons.push(format!(
                "{what} is {value}, not a finite number (check the parameters)"
            ));
        } else if value > limit {
            let e = Exceedance {
                kind,
                value,
                limit,
                t_s,
            };
            reasons.push(e.to_string());
            exceedances.push(e);
            if kind == LimitKind::Traction && s.f_roll_n >= limit {
                reasons.push(format!(
                    "rolling resistance alone, Cr m g cos θ = {:.0} N, exceeds the {:.0} N \
                         traction limit: the car could not keep moving even at constant low speed",
                    s.f_roll_n, limit
                ));
            }
        }
    }
    Verdict {
        cycle: s.cycle.clone(),
        pass: reasons.is_empty(),
        exceedances,
        reasons,
        details,
    }
}

impl fmt::Display for Verdict {
    /// `udds: PASS (…details…)` or `udds: FAIL: reason; reason`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.pass {
            write!(f, "{}: PASS ({})", self.cycle, self.details.join("; "))
        } else {
            write!(f, "{}: FAIL: {}", self.cycle, self.reasons.join("; "))
        }
    }
}

/// One row of the paper's Table 2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperRow {
    /// Our cycle name ([`drive_cycles::BUILTIN_NAMES`]).
    pub cycle: &'static str,
    /// The paper's label.
    pub label: &'static str,
    /// "Max Traction Force", N.
    pub max_traction_n: f64,
    /// "Max Brake Force", N (magnitude).
    pub max_brake_n: f64,
}

/// The paper's Table 2, "Comparison of plant response in tracking different drive cycles", as
/// printed, for reporting beside our numbers, not as a target. The values are read off the
/// paper's plots (Figs. 9 to 11) and rounded to 100 N or more (the text says "around +2300 N",
/// "approximately +2400 N" for HWFET, which the table gives as 2500 N); the paper prints
/// `Cr = 0.31` (which cannot be what it simulated); and its WLTC prose ("23.26 km", "up to
/// 20 m/s") does not match the Class 2 cycle. So the table need not be reproducible.
pub const PAPER_TABLE2: [PaperRow; 3] = [
    PaperRow {
        cycle: "udds",
        label: "UDSS",
        max_traction_n: 2300.0,
        max_brake_n: 2000.0,
    },
    PaperRow {
        cycle: "hwfet",
        label: "HWFET",
        max_traction_n: 2500.0,
        max_brake_n: 2000.0,
    },
    PaperRow {
        cycle: "wltc_class2",
        label: "WLTP Class 2",
        max_traction_n: 2000.0,
        max_brake_n: 1500.0,
    },
];

/// The paper's Table 2 row for one of our cycle names.
pub fn paper_table2(cycle: &str) -> Option<&'static PaperRow> {
    PAPER_TABLE2.iter().find(|r| r.cycle == cycle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_format() {
        let e = Exceedance {
            kind: LimitKind::Traction,
            value: 4987.2,
            limit: 2500.0,
            t_s: 187.0,
        };
        assert_eq!(
            e.to_string(),
            "peak traction 4987 N exceeds the 2500 N limit at t = 187 s"
        );
        let e = Exceedance {
            value: 2500.04,
            t_s: 12.5,
            ..e
        };
        assert_eq!(
            e.to_string(),
            "peak traction 2500.04 N exceeds the 2500 N limit at t = 12.50 s"
        );
        let e = Exceedance {
            kind: LimitKind::Power,
            value: 95_321.0,
            limit: 92_500.0,
            t_s: 300.0,
        };
        assert_eq!(
            e.to_string(),
            "peak traction power 95.3 kW exceeds the 92.5 kW limit at t = 300 s"
        );
    }

    #[test]
    fn the_sample_reading_is_the_series_maximum_and_never_above_the_exact_one() {
        for c in Cycle::builtins() {
            for theta in [0.0, 0.02] {
                let p = Params::default();
                let s = summarize(&c, &p, theta);
                let series = series(&c, &p, theta);
                let max =
                    |f: &dyn Fn(&DemandSample) -> f64| series.iter().map(f).fold(0.0_f64, f64::max);
                assert_eq!(s.peak_traction_sample_n, max(&|d| d.f_traction_n));
                assert_eq!(s.peak_brake_sample_n, max(&|d| d.f_brake_n));
                assert_eq!(s.peak_power_sample_w, max(&|d| d.power_w));
                assert!(s.peak_traction_sample_n <= s.peak_traction_n);
                assert!(s.peak_brake_sample_n <= s.peak_brake_n);
                assert!(s.peak_power_sample_w <= s.peak_power_w);
            }
        }
        // A right-hand limit the samples miss: a hard deceleration, then a gentle one. At t = 1 s
        // the backward difference still sees the hard one; the exact peak is just after it.
        let c = Cycle::new("coast", vec![0.0, 1.0, 2.0], vec![30.0, 29.0, 28.99], None).unwrap();
        let s = summarize(&c, &Params::default(), 0.0);
        assert!(s.peak_traction_sample_n < s.peak_traction_n, "{s:?}");
        assert_eq!(
            (s.peak_traction_t_s, s.peak_traction_sample_t_s),
            (1.0, 2.0)
        );
    }

    #[test]
    fn nan_never_passes() {
        let c = Cycle::builtin("hwfet").unwrap();
        let p = Params {
            m: f64::NAN,
            ..Params::default()
        };
        let s = summarize(&c, &p, 0.0);
        assert!(s.peak_traction_n.is_nan());
        let v = check(&Limits::default(), &s);
        assert!(!v.pass);
        assert!(v.reasons[0].contains("not a finite number"), "{v}");
    }
}
