//! The force demand of the drive cycles, checked against computations written here, independently
//! of `src/demand.rs`: a dense brute force over the linear interpolant, one-sided differences at
//! the samples, and closed forms for synthetic cycles. No number is copied from the program.

use std::time::Instant;

use drive_cycles::Cycle;
use vehicle_physics::{Limits, Params};
use vehicle_verify::demand::{
    self, DemandSample, DemandSummary, LimitKind, PAPER_TABLE2, paper_table2,
};

/// The test's own force law: Eq. 1 rearranged, with the standstill rule (no force when the car
/// stands, v = 0 and a = 0).
fn force(p: &Params, theta: f64, v: f64, a: f64) -> f64 {
    if v == 0.0 && a == 0.0 {
        return 0.0;
    }
    let roll = p.cr * p.m * p.g * theta.cos();
    let slope = p.m * p.g * theta.sin();
    let aero = 0.5 * p.rho_a * p.c_d * p.a_f * v * v;
    p.m * a + roll + slope + aero
}

/// Peaks found by evaluating the interpolant at `n + 1` evenly spaced points of every interval
/// (endpoints included, as one-sided values with the interval's slope).
struct Brute {
    traction: (f64, f64),
    brake: (f64, f64),
    power: (f64, f64),
    brake_power: (f64, f64),
    /// Bound on how far the sampled brake-power peak can be below the true one (see below).
    brake_power_tol: f64,
}

fn brute(c: &Cycle, p: &Params, theta: f64, n: usize) -> Brute {
    let (ts, vs) = (c.time_s(), c.speed_mps());
    let start = (0.0, ts[0]);
    let mut b = Brute {
        traction: start,
        brake: start,
        power: start,
        brake_power: start,
        brake_power_tol: 0.0,
    };
    let k = 0.5 * p.rho_a * p.c_d * p.a_f;
    for i in 1..ts.len() {
        let (t0, t1, v0, v1) = (ts[i - 1], ts[i], vs[i - 1], vs[i]);
        let a = (v1 - v0) / (t1 - t0);
        for j in 0..=n {
            let s = j as f64 / n as f64;
            let t = t0 + s * (t1 - t0);
            let v = if j == n { v1 } else { v0 + s * (v1 - v0) };
            let f = force(p, theta, v, a);
            let up = |best: &mut (f64, f64), x: f64| {
                if x > best.0 {
                    *best = (x, t);
                }
            };
            up(&mut b.traction, f);
            up(&mut b.brake, -f);
            up(&mut b.power, f * v);
            up(&mut b.brake_power, -f * v);
        }
        // P(t) = F v is smooth inside an interval with P''(t) = 6 k v a² (F' = 2kva, v' = a).
        // Sampling a smooth function at spacing h misses its extreme by at most max|P''| h² / 8.
        let h = (t1 - t0) / n as f64;
        let p2 = 6.0 * k * v0.max(v1) * a * a;
        b.brake_power_tol = b.brake_power_tol.max(p2 * h * h / 8.0);
    }
    b
}

fn close(what: &str, exact: f64, approx: f64, tol: f64) {
    assert!(
        (exact - approx).abs() <= tol,
        "{what}: exact {exact} vs independent {approx} (tolerance {tol})"
    );
}

/// Force peaks are attained at interval endpoints, which the brute force evaluates too; the only
/// difference is rounding in v0 + s (v1 − v0) and in the force sum: ~1e-12 relative. 1e-6 N and
/// 1e-4 W are far above that and far below anything physical.
const F_TOL: f64 = 1e-6;
const P_TOL: f64 = 1e-4;

fn check_against_brute(c: &Cycle, p: &Params, theta: f64) -> DemandSummary {
    let s = demand::summarize(c, p, theta);
    let b = brute(c, p, theta, 64);
    let name = c.name();
    close(
        &format!("{name} traction"),
        s.peak_traction_n,
        b.traction.0,
        F_TOL,
    );
    close(&format!("{name} brake"), s.peak_brake_n, b.brake.0, F_TOL);
    close(&format!("{name} power"), s.peak_power_w, b.power.0, P_TOL);
    // Brake power may peak inside an interval: the exact value is at least the sampled one and
    // at most the sampling bound above it.
    assert!(
        s.peak_brake_power_w >= b.brake_power.0 - P_TOL,
        "{name} brake power {} < sampled {}",
        s.peak_brake_power_w,
        b.brake_power.0
    );
    close(
        &format!("{name} brake power"),
        s.peak_brake_power_w,
        b.brake_power.0,
        b.brake_power_tol + P_TOL,
    );
    // Endpoint peaks: the same instant (ties cannot split: F jumps at samples by m Δa ≫ 1e-6).
    assert_eq!(s.peak_traction_t_s, b.traction.1, "{name} traction time");
    assert_eq!(s.peak_brake_t_s, b.brake.1, "{name} brake time");
    assert_eq!(s.peak_power_t_s, b.power.1, "{name} power time");
    s
}

#[test]
fn peaks_match_a_dense_brute_force_over_the_interpolant() {
    for c in Cycle::builtins() {
        for theta in [0.0, 0.03, -0.03] {
            check_against_brute(&c, &Params::default(), theta);
        }
        let heavy = Params {
            m: 2000.0,
            c_d: 0.6,
            ..Params::default()
        };
        check_against_brute(&c, &heavy, 0.0);
    }
}

/// The Simulink-like reading: at each sample, the force with the backward difference and with the
/// forward difference. Together these are exactly the one-sided values at all interval endpoints,
/// so their extremes are the exact force and power peaks; the backward ones alone are what a
/// derivative block sees, and can only be lower.
#[test]
fn peaks_match_one_sided_differences_at_the_samples() {
    let p = Params::default();
    for c in Cycle::builtins() {
        let (ts, vs) = (c.time_s(), c.speed_mps());
        let n = ts.len();
        let d = |i: usize| (vs[i] - vs[i - 1]) / (ts[i] - ts[i - 1]);
        let mut both = (f64::MIN, f64::MAX, f64::MIN);
        let mut backward = (f64::MIN, f64::MAX);
        for (i, &v) in vs.iter().enumerate() {
            let mut sides = Vec::new();
            if i > 0 {
                sides.push(d(i));
            }
            if i + 1 < n {
                sides.push(d(i + 1));
            }
            for (k, &a) in sides.iter().enumerate() {
                let f = force(&p, 0.0, v, a);
                both = (both.0.max(f), both.1.min(f), both.2.max(f * v));
                if i > 0 && k == 0 {
                    backward = (backward.0.max(f), backward.1.min(f));
                }
            }
        }
        let s = demand::summarize(&c, &p, 0.0);
        close("traction", s.peak_traction_n, both.0.max(0.0), F_TOL);
        close("brake", s.peak_brake_n, (-both.1).max(0.0), F_TOL);
        close("power", s.peak_power_w, both.2.max(0.0), P_TOL);
        assert!(s.peak_traction_n >= backward.0 - F_TOL);
        assert!(s.peak_brake_n >= -backward.1 - F_TOL);

        // And the program's own series is that backward reading.
        let series = demand::series(&c, &p, 0.0);
        let smax = series.iter().map(|x| x.f_traction_n).fold(0.0, f64::max);
        let bmax = series.iter().map(|x| x.f_brake_n).fold(0.0, f64::max);
        close("series traction", smax, backward.0.max(0.0), F_TOL);
        close("series brake", bmax, (-backward.1).max(0.0), F_TOL);
    }
}

#[test]
fn series_is_consistent_sample_by_sample() {
    let p = Params::default();
    let theta = 0.02;
    for c in Cycle::builtins() {
        let (ts, vs) = (c.time_s(), c.speed_mps());
        let series = demand::series(&c, &p, theta);
        assert_eq!(series.len(), c.len());
        for (i, x) in series.iter().enumerate() {
            let a = if i == 0 {
                (vs[1] - vs[0]) / (ts[1] - ts[0])
            } else {
                (vs[i] - vs[i - 1]) / (ts[i] - ts[i - 1])
            };
            assert_eq!((x.t_s, x.v_mps, x.a_mps2), (ts[i], vs[i], a));
            let f = force(&p, theta, vs[i], a);
            assert!((x.f_total_n - f).abs() < 1e-9, "{} t={}", c.name(), x.t_s);
            let sum = p.m * a + x.f_roll_n + x.f_aero_n + x.f_slope_n;
            if vs[i] == 0.0 && a == 0.0 {
                assert_eq!((x.f_total_n, x.f_roll_n, x.f_slope_n), (0.0, 0.0, 0.0));
            } else {
                assert!((x.f_total_n - sum).abs() < 1e-9);
            }
            assert_eq!(x.f_traction_n - x.f_brake_n, x.f_total_n);
            assert!(x.f_traction_n == 0.0 || x.f_brake_n == 0.0);
            assert_eq!(x.power_w, x.f_total_n * x.v_mps);
        }
        // A reused buffer gives the same series.
        let mut buf = Vec::with_capacity(10);
        demand::series_into(&c, &p, theta, &mut buf);
        assert_eq!(buf, series);
    }
}

/// A single ramp 0 → 20 m/s in 10 s, then a stop: closed forms.
#[test]
fn a_ramp_has_its_closed_form_peaks() {
    let p = Params::default();
    let c = Cycle::from_points(
        "ramp",
        &[(0.0, 0.0), (10.0, 20.0), (20.0, 0.0), (25.0, 0.0)],
    );
    let s = demand::summarize(&c, &p, 0.0);
    let roll = p.cr * p.m * p.g;
    let k = 0.5 * p.rho_a * p.c_d * p.a_f;
    let f_top = 2.0 * p.m + roll + k * 400.0;
    assert!((s.peak_traction_n - f_top).abs() < 1e-9);
    assert_eq!(s.peak_traction_t_s, 10.0);
    assert!((s.peak_power_w - f_top * 20.0).abs() < 1e-7);
    // Braking at −2 m/s²: the strongest at the stop (no drag left to help), t = 20 s.
    assert!((s.peak_brake_n - (2.0 * p.m - roll)).abs() < 1e-9);
    assert_eq!(s.peak_brake_t_s, 20.0);
    // Starting from rest needs F_roll overcome at t = 0+ (the one-sided limit).
    let series = demand::series(&c, &p, 0.0);
    assert_eq!(series[0].f_roll_n, roll);
    assert_eq!(series[3].f_total_n, 0.0); // standing at the end
    assert!((s.f_roll_n - roll).abs() < 1e-12);
}

/// A gentle deceleration where braking power peaks inside the interval, at v* = √(−c / 3k).
#[test]
fn brake_power_can_peak_inside_an_interval() {
    let p = Params::default();
    // 30 → 0 m/s at −0.5 m/s².
    let c = Cycle::new("coast", vec![0.0, 60.0], vec![30.0, 0.0], None).unwrap();
    let k = 0.5 * p.rho_a * p.c_d * p.a_f;
    let cst = -0.5 * p.m + p.cr * p.m * p.g;
    let v_star = (-cst / (3.0 * k)).sqrt();
    assert!(v_star > 0.0 && v_star < 30.0, "{v_star}");
    let p_star = -(cst * v_star + k * v_star.powi(3));
    let s = demand::summarize(&c, &p, 0.0);
    assert!((s.peak_brake_power_w - p_star).abs() < 1e-6);
    assert!((s.peak_brake_power_t_s - (30.0 - v_star) / 0.5).abs() < 1e-9);
    // Both endpoints are lower: this is not an endpoint value.
    let end = |v: f64| -(cst + k * v * v) * v;
    assert!(p_star > end(30.0) + 1000.0 && p_star > end(0.0));
}

#[test]
fn standing_cycle_needs_nothing() {
    let c = Cycle::new("parked", vec![0.0, 1.0, 2.0], vec![0.0; 3], None).unwrap();
    let s = demand::summarize(&c, &Params::default(), 0.1);
    assert_eq!(
        (s.peak_traction_n, s.peak_brake_n, s.peak_power_w),
        (0.0, 0.0, 0.0)
    );
    assert!(demand::check(&Limits::default(), &s).pass);
}

#[test]
fn printed_cr_fails_the_traction_limit_because_of_rolling_resistance() {
    let p = Params {
        cr: 0.31,
        ..Params::default()
    };
    let roll = 0.31 * 1524.0 * 9.81; // 4634.6 N
    for c in Cycle::builtins() {
        let s = check_against_brute(&c, &p, 0.0);
        assert!((s.f_roll_n - roll).abs() < 1e-9);
        assert!(s.peak_traction_n > roll);
        let v = demand::check(&Limits::default(), &s);
        println!("Cr = 0.31: {v}");
        assert!(!v.pass);
        assert!(v.exceedances.iter().any(|e| e.kind == LimitKind::Traction));
        let reason = v.reasons.join("; ");
        assert!(reason.contains(&format!(
            "peak traction {:.0} N exceeds the 2500 N limit at t = ",
            s.peak_traction_n
        )));
        assert!(
            reason.contains("rolling resistance alone, Cr m g cos θ = 4635 N, exceeds the 2500 N"),
            "{reason}"
        );
    }
}

#[test]
fn default_parameters_report_and_verdicts_follow_the_numbers() {
    let p = Params::default();
    let limits = Limits::default();
    for c in Cycle::builtins() {
        let s = check_against_brute(&c, &p, 0.0);
        let st = c.stats();
        let paper = paper_table2(c.name()).unwrap();
        println!(
            "{:12} traction {:7.1} N at {:6} s | brake {:7.1} N at {:6} s | power {:5.1} kW at {:6} s | \
             brake power {:5.1} kW at {:8.2} s | paper Table 2: {} / {} N",
            c.name(),
            s.peak_traction_n,
            s.peak_traction_t_s,
            s.peak_brake_n,
            s.peak_brake_t_s,
            s.peak_power_w / 1e3,
            s.peak_power_t_s,
            s.peak_brake_power_w / 1e3,
            s.peak_brake_power_t_s,
            paper.max_traction_n,
            paper.max_brake_n,
        );
        // Physics: the peaks bracket the pure inertial force of the steepest slopes.
        let roll = p.cr * p.m * p.g;
        assert!(s.peak_traction_n >= p.m * st.max_accel_mps2 + roll);
        assert!(s.peak_brake_n <= p.m * st.max_decel_mps2 - roll + 1e-9);
        assert!(s.peak_brake_n > 0.5 * p.m * st.max_decel_mps2);
        // Verdict follows the numbers.
        let v = demand::check(&limits, &s);
        println!("  {v}");
        let within = s.peak_traction_n <= limits.f_traction_max
            && s.peak_brake_n <= limits.f_brake_max
            && s.peak_power_w <= limits.p_traction_max;
        assert_eq!(v.pass, within);
        assert_eq!(v.reasons.is_empty(), within);
        assert_eq!(v.details.len(), 3);
        assert!(s.peak_brake_n < limits.f_brake_max); // braking is nowhere near 7460 N
    }
}

#[test]
fn paper_table2_is_the_paper() {
    let rows: Vec<_> = PAPER_TABLE2
        .iter()
        .map(|r| (r.label, r.max_traction_n, r.max_brake_n))
        .collect();
    assert_eq!(
        rows,
        [
            ("UDSS", 2300.0, 2000.0),
            ("HWFET", 2500.0, 2000.0),
            ("WLTP Class 2", 2000.0, 1500.0)
        ]
    );
    for r in &PAPER_TABLE2 {
        assert!(Cycle::builtin(r.cycle).is_ok());
    }
}

#[test]
fn csv_output() {
    let c = Cycle::builtin("hwfet").unwrap();
    let series = demand::series(&c, &Params::default(), 0.0);
    let mut out = Vec::new();
    demand::write_series_csv(&mut out, &series).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(DemandSample::CSV_HEADER));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), c.len());
    assert!(rows.iter().all(|r| r.len() == 10));
    // Round trip: Rust prints the shortest representation that parses back exactly.
    assert_eq!(rows[100][3], series[100].f_total_n);
}

/// All three cycles, summary and series, well under 1 ms in release. (In a debug build the time
/// is printed, not asserted.) Run: `cargo test --release --test demand timing -- --nocapture`.
#[test]
fn timing() {
    let cycles = Cycle::builtins();
    let p = Params::default();
    let mut buf = Vec::new();
    let mut best = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..50 {
        let t = Instant::now();
        for c in &cycles {
            let s = demand::summarize(c, &p, 0.0);
            demand::series_into(c, &p, 0.0, &mut buf);
            sink += s.peak_traction_n + buf[buf.len() / 2].f_total_n;
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    assert!(sink > 0.0);
    println!("summary + series of 3 cycles: {:.1} µs", best * 1e6);
    if !cfg!(debug_assertions) {
        assert!(best < 0.25e-3, "{best} s");
    }
}

/// A graded cycle's demand, worked by hand: at a constant 10 m/s the force on each interval is
/// `Cr m g cos θ + m g sin θ + k v²` with the road's slope there (6 % up, then 4 % down), and
/// with m_rot and F1 the acceleration multiplies m + m_rot and F1 v adds.
#[test]
fn graded_cycle_demand_uses_the_road_per_interval() {
    let text = "time_s,speed_mps,grade_pct\n0,10,0\n10,10,6\n20,10,-4\n30,12,0\n";
    let c = Cycle::from_csv_str("hill", text).unwrap();
    let p = Params::default();
    let up = 0.06f64.atan();
    let s = demand::summarize(&c, &p, 0.0);
    let want = force(&p, up, 10.0, 0.0);
    assert!(
        (s.peak_traction_n - want).abs() <= 1e-9 * want,
        "{} vs {want}",
        s.peak_traction_n
    );
    assert_eq!(s.peak_traction_t_s, 10.0, "at the foot of the hill");
    assert_eq!(s.road_theta_max_rad, Some(up));
    assert_eq!(s.road_theta_min_rad, Some((-0.04f64).atan()));
    let series = demand::series(&c, &p, 0.0);
    // Sample 2 sees the interval ending there: the climb.
    assert!((series[2].f_total_n - want).abs() <= 1e-9 * want);
    assert!((series[2].f_slope_n - p.m * p.g * up.sin()).abs() < 1e-9);
    // The descent at 10 -> 12 m/s: a = 0.2 m/s², with m_rot = 50 and F1 = 10.
    let q = Params {
        m_rot: 50.0,
        f1: 10.0,
        ..p
    };
    let down = (-0.04f64).atan();
    let series = demand::series(&c, &q, 0.0);
    let want = (q.m + 50.0) * 0.2
        + q.cr * q.m * q.g * down.cos()
        + q.m * q.g * down.sin()
        + 0.5 * q.rho_a * q.c_d * q.a_f * 144.0
        + 10.0 * 12.0;
    assert!(
        (series[3].f_total_n - want).abs() <= 1e-9 * want.abs(),
        "{} vs {want}",
        series[3].f_total_n
    );
    // Without a grade column nothing changes: the same cycle as a flat one.
    let flat = Cycle::new("flat", c.time_s().to_vec(), c.speed_mps().to_vec(), None).unwrap();
    assert_eq!(demand::summarize(&flat, &p, 0.0).road_theta_max_rad, None);
}
