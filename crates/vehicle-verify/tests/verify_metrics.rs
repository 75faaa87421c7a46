//! The EPA tolerance check and the SAE J2951 ratings on hand-made traces with known answers.

use drive_cycles::Cycle;
use vehicle_verify::epa::{self, TWO_MPH_MPS, Tolerance};
use vehicle_verify::j2951::{self, RoadLoad};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

// --- EPA ------------------------------------------------------------------------------------

/// 0 until 10 s, up to 20 m/s at 20 s (2 m/s²), hold to 40 s, down to 0 at 50 s, 0 to 60 s.
fn ramp() -> Cycle {
    Cycle::new(
        "ramp",
        vec![0.0, 10.0, 20.0, 40.0, 50.0, 60.0],
        vec![0.0, 0.0, 20.0, 20.0, 0.0, 0.0],
        None,
    )
    .unwrap()
}

fn grid(h: f64, end: f64) -> Vec<f64> {
    let n = (end / h).round() as usize;
    (0..=n).map(|k| k as f64 * h).collect()
}

#[test]
fn epa_band_is_exact_on_the_interpolant() {
    let c = ramp();
    // On the up-ramp: window [14, 16] s → [8, 12] m/s, widened by 2 mph.
    let (lo, hi) = epa::band(&c, 15.0, Tolerance::default());
    assert!(close(lo, 8.0 - TWO_MPH_MPS, 1e-12), "{lo}");
    assert!(close(hi, 12.0 + TWO_MPH_MPS, 1e-12), "{hi}");
    // Over the corner at 20 s: window [19.5, 21.5] → min 19 (at 19.5), max 20 (the sample).
    assert_eq!(epa::window_extremes(&c, 19.5, 21.5), (19.0, 20.0));
    // Clipped at the cycle's start.
    assert_eq!(epa::window_extremes(&c, -1.0, 0.5), (0.0, 0.0));
    assert_eq!(TWO_MPH_MPS, 0.89408);
}

#[test]
fn epa_the_schedule_itself_and_a_one_second_lag_pass() {
    let c = ramp();
    let t = grid(0.01, 60.0);
    let v: Vec<f64> = t.iter().map(|&t| c.speed_at(t)).collect();
    let r = epa::check(&c, &t, &v, Tolerance::default());
    assert!(r.violations.is_empty());
    assert_eq!(r.samples, t.len());
    // The smallest margin is the full 2 mph, on the flat parts.
    assert!(close(r.min_margin_mps, TWO_MPH_MPS, 1e-9));
    // A lag of exactly 1 s stays inside the ±1 s window, whatever the slope.
    let lag: Vec<f64> = t.iter().map(|&t| c.speed_at(t - 1.0)).collect();
    assert!(
        epa::check(&c, &t, &lag, Tolerance::default())
            .violations
            .is_empty()
    );
}

#[test]
fn epa_a_half_second_bump_is_one_violation_of_half_a_second() {
    let c = ramp();
    let t = grid(0.01, 60.0);
    // 3 mph too fast from 30.00 to 30.49 s (50 samples) during the 20 m/s cruise: 1 mph above.
    let v: Vec<f64> = t
        .iter()
        .map(|&t| {
            c.speed_at(t)
                + if (30.0..30.495).contains(&t) {
                    3.0 * 0.44704
                } else {
                    0.0
                }
        })
        .collect();
    let r = epa::check(&c, &t, &v, Tolerance::default());
    assert_eq!(r.violations.len(), 1);
    assert_eq!(r.samples_outside, 50);
    let viol = r.violations[0];
    assert!(close(viol.duration_s, 0.5, 1e-9), "{viol:?}");
    assert!(close(r.total_time_s, 0.5, 1e-9));
    assert!(close(viol.start_s, 30.0, 1e-9) && close(viol.end_s, 30.49, 1e-9));
    assert!(viol.above);
    assert!(close(viol.worst_mps, 0.44704, 1e-9));
    assert!(close(r.min_margin_mps, -0.44704, 1e-9));
    assert!(
        viol.describe().contains("above the band"),
        "{}",
        viol.describe()
    );
}

#[test]
fn epa_a_two_second_lag_on_a_steep_ramp_fails_on_both_ramps() {
    let c = ramp();
    let t = grid(0.1, 60.0);
    let lag: Vec<f64> = t.iter().map(|&t| c.speed_at(t - 2.0)).collect();
    let r = epa::check(&c, &t, &lag, Tolerance::default());
    // 2 s behind at 2 m/s² is 4 m/s behind the schedule and 2 m/s behind the window's minimum:
    // 2 − 0.894 m/s below the band going up, as much above it coming down.
    assert_eq!(r.violations.len(), 2, "{:?}", r.violations);
    assert!(!r.violations[0].above && r.violations[1].above);
    for v in &r.violations {
        assert!(close(v.worst_mps, 2.0 - TWO_MPH_MPS, 1e-9), "{v:?}");
    }
    // Going up, the lag is below the band from 11.447 s (where the window's minimum 2 (t − 11)
    // passes 0.894 m/s while the lagged car still stands) to 21.553 s (where 2 (t − 12) reaches
    // 20 − 0.894): 10.106 s, i.e. the 101 samples 11.5 … 21.5 s of the 0.1 s grid.
    assert!(close(r.violations[0].start_s, 11.5, 1e-12));
    assert!(close(r.violations[0].end_s, 21.5, 1e-12));
    assert!(
        close(r.violations[0].duration_s, 10.1, 1e-9),
        "{:?}",
        r.violations[0]
    );
}

#[test]
fn epa_nan_is_outside() {
    let c = ramp();
    let r = epa::check(
        &c,
        &[0.0, 1.0, 2.0],
        &[0.0, f64::NAN, 0.0],
        Tolerance::default(),
    );
    assert_eq!(r.violations.len(), 1);
    assert_eq!(r.samples_outside, 1);
}

// --- SAE J2951 ------------------------------------------------------------------------------

/// 10 Hz: 10 samples at 0, `n` at `v`, 10 at 0 (a step trace: its filtered edges are ≥ v/25, far
/// above the 0.03 m/s truncation, so scaling it scales every filtered sample).
fn block(v: f64, n: usize) -> Vec<f64> {
    let mut out = vec![0.0; 10];
    out.extend(std::iter::repeat_n(v, n));
    out.extend(std::iter::repeat_n(0.0, 10));
    out
}

const NO_ROAD: RoadLoad = RoadLoad {
    a_n: 0.0,
    b_n_per_mps: 0.0,
    c_n_per_mps2: 0.0,
};

#[test]
fn j2951_identical_traces_rate_zero() {
    let t = block(10.0, 200);
    let road = RoadLoad {
        a_n: 194.0,
        b_n_per_mps: 0.0,
        c_n_per_mps2: 0.42,
    };
    let r = j2951::rate(&t, &t, road, 1524.0);
    for x in [
        r.iwr_pct,
        r.ascr_pct,
        r.eer_pct,
        r.er_pct,
        r.dr_pct,
        r.rmsse_mps,
    ] {
        assert_eq!(x, 0.0, "{r:?}");
    }
    assert!(r.iw_target_j > 0.0 && r.ce_target_j > r.iw_target_j);
    assert_eq!(r.samples, 220);
}

#[test]
fn j2951_a_trace_ten_percent_faster_everywhere() {
    // v_d = 1.1 v_t: distances and accelerations ×1.1, inertial work ×1.21.
    let t = block(10.0, 200);
    let d: Vec<f64> = t.iter().map(|v| 1.1 * v).collect();
    let r = j2951::rate(&t, &d, NO_ROAD, 1500.0);
    assert!(close(r.dr_pct, 10.0, 1e-12), "{r:?}");
    assert!(close(r.ascr_pct, 10.0, 1e-12));
    assert!(close(r.iwr_pct, 21.0, 1e-12));
    // No road load: cycle energy = positive inertial work, so ER = IWR.
    assert!(close(r.er_pct, 21.0, 1e-12));
    assert!(close(r.eer_pct, 100.0 * (1.0 - 1.1 / 1.21), 1e-12));
    // Drag only (no inertia): energy ∝ v³ → ER = 1.1³ − 1.
    let drag = RoadLoad {
        c_n_per_mps2: 0.42,
        ..NO_ROAD
    };
    let r = j2951::rate(&t, &d, drag, 0.0);
    assert!(close(r.er_pct, 33.1, 1e-12), "{r:?}");
    assert!(close(r.eer_pct, 100.0 * (1.0 - 1.1 / 1.331), 1e-12));
    assert!(r.iwr_pct.is_nan(), "no inertia: IWR is 0/0");
}

#[test]
fn j2951_a_shifted_trace_has_zero_ratings_and_a_known_rmsse() {
    // A trapezoid (ramps of 0.2 m/s per sample) and the same 0.5 s (5 samples) later.
    let mut t = vec![0.0; 20];
    t.extend((1..=50).map(|i| 0.2 * i as f64));
    t.extend(std::iter::repeat_n(10.0, 100));
    t.extend((0..50).rev().map(|i| 0.2 * i as f64));
    t.extend(vec![0.0; 30]);
    let mut d = vec![0.0; 5];
    d.extend_from_slice(&t[..t.len() - 5]);
    let r = j2951::rate(&t, &d, NO_ROAD, 1500.0);
    for x in [r.iwr_pct, r.ascr_pct, r.er_pct, r.dr_pct, r.eer_pct] {
        assert!(x.abs() < 1e-9, "{r:?}");
    }
    assert!(r.rmsse_mps > 0.0);
}

#[test]
fn j2951_rmsse_of_a_constant_offset() {
    // 10 vs 11 m/s at every sample. The filter's ends (two samples set to 0 per pass) leave
    // weights 0, 0, 0.6, 0.8, 1, …, 1, 0.8, 0.6, 0, 0 on the offset: Σ w² = n − 6.
    let n = 500;
    let t = vec![10.0; n];
    let d = vec![11.0; n];
    let r = j2951::rate(&t, &d, NO_ROAD, 1500.0);
    let expected = ((n as f64 - 6.0) / n as f64).sqrt();
    assert!(
        close(r.rmsse_mps, expected, 1e-12),
        "{} vs {expected}",
        r.rmsse_mps
    );
    assert!(close(r.rmsse_kmh(), 3.6 * expected, 1e-12));
    assert!(close(r.rmsse_mph(), expected / 0.44704, 1e-12));
}

#[test]
fn j2951_filter_truncates_and_resample_interpolates() {
    // A single sample of 0.5 m/s spreads to at most 0.5·5/25 = 0.1 m/s; the samples that get
    // 0.02 and 0.04 straddle the truncation at 0.03.
    let mut v = vec![0.0; 20];
    v[10] = 0.5;
    let f = j2951::filter(&v);
    assert!(close(f[10], 0.1, 1e-12), "{f:?}");
    assert_eq!(f[6], 0.0, "0.02 m/s is truncated");
    assert!(close(f[7], 0.04, 1e-12), "{f:?}");
    let r = j2951::resample(&[0.0, 1.0, 3.0], &[0.0, 10.0, 0.0], 0.1);
    assert_eq!(r.len(), 31);
    assert!(close(r[5], 5.0, 1e-12) && close(r[20], 5.0, 1e-12));
    assert_eq!(r[30], 0.0);
}
