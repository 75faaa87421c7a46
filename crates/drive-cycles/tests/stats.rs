//! Cycle and phase statistics against independent computations: a fine sampling of the
//! interpolant through `Cycle::speed_at` (no shared code with the statistics), the sums of the
//! phases, and the published UDDS bag figures.

use drive_cycles::{Cycle, CycleStats, UDDS_BAGS};

/// Midpoint sampling of the interpolant with `per_s` points per second: distance, moving time,
/// `∫ v a⁺ dt` with `a` the centred difference of `speed_at` (the samples are at whole seconds
/// for the shipped cycles, the midpoints never straddle one).
fn sampled(c: &Cycle, t0: f64, t1: f64, per_s: usize) -> (f64, f64, f64) {
    let n = ((t1 - t0) * per_s as f64).round() as usize;
    let dt = (t1 - t0) / n as f64;
    let d = 1e-3 * dt;
    let (mut dist, mut moving, mut pos) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let t = t0 + (k as f64 + 0.5) * dt;
        let v = c.speed_at(t);
        let a = (c.speed_at(t + d) - c.speed_at(t - d)) / (2.0 * d);
        dist += v * dt;
        if v > 0.0 {
            moving += dt;
        }
        pos += v * a.max(0.0) * dt;
    }
    (dist, moving, pos)
}

fn close(what: &str, got: f64, expected: f64, rel: f64) {
    assert!(
        (got - expected).abs() <= rel * expected.abs().max(1e-12),
        "{what}: got {got}, expected {expected}"
    );
}

#[test]
fn figures_match_a_fine_sampling_of_the_interpolant() {
    for c in Cycle::builtins() {
        let s = c.stats();
        let (dist, moving, pos) = sampled(&c, c.start_s(), c.end_s(), 200);
        let name = c.name();
        close(&format!("{name} distance"), s.distance_m, dist, 1e-9);
        close(
            &format!("{name} moving time"),
            s.moving_time_s,
            moving,
            1e-9,
        );
        close(&format!("{name} RPA"), s.rpa_mps2, pos / dist, 1e-6);
        close(
            &format!("{name} idle share"),
            s.idle_share_pct,
            100.0 * (s.duration_s - moving) / s.duration_s,
            1e-9,
        );
        close(
            &format!("{name} mean moving speed"),
            s.mean_moving_speed_mps,
            dist / moving,
            1e-9,
        );
        for p in &s.phases {
            let (dist, moving, pos) = sampled(&c, p.start_s, p.end_s, 200);
            let what = format!("{name} {}", p.name());
            close(&format!("{what} distance"), p.stats.distance_m, dist, 1e-9);
            close(
                &format!("{what} moving"),
                p.stats.moving_time_s,
                moving,
                1e-9,
            );
            close(&format!("{what} RPA"), p.stats.rpa_mps2, pos / dist, 1e-6);
        }
    }
}

/// The phases partition the cycle: durations, distances, stops and idle time add up, the cycle's
/// maxima are the phases' maxima, and RPA is the distance-weighted mean of the phases'.
fn assert_partition(s: &CycleStats) {
    let sum = |f: &dyn Fn(&CycleStats) -> f64| s.phases.iter().map(|p| f(&p.stats)).sum::<f64>();
    let name = &s.name;
    close(
        &format!("{name} durations"),
        sum(&|p| p.duration_s),
        s.duration_s,
        1e-12,
    );
    close(
        &format!("{name} distances"),
        sum(&|p| p.distance_m),
        s.distance_m,
        1e-12,
    );
    close(
        &format!("{name} idle"),
        sum(&|p| p.idle_time_s),
        s.idle_time_s,
        1e-12,
    );
    close(
        &format!("{name} RPA"),
        sum(&|p| p.rpa_mps2 * p.distance_m) / s.distance_m,
        s.rpa_mps2,
        1e-12,
    );
    assert_eq!(
        s.phases.iter().map(|p| p.stats.stops).sum::<usize>(),
        s.stops
    );
    let max =
        |f: &dyn Fn(&CycleStats) -> f64| s.phases.iter().map(|p| f(&p.stats)).fold(0.0, f64::max);
    assert_eq!(max(&|p| p.max_speed_mps), s.max_speed_mps);
    assert_eq!(max(&|p| p.max_accel_mps2), s.max_accel_mps2);
    assert_eq!(max(&|p| p.max_decel_mps2), s.max_decel_mps2);
    for w in s.phases.windows(2) {
        assert_eq!(w[0].end_s, w[1].start_s, "{name}: phases are contiguous");
    }
}

#[test]
fn wltc_and_udds_phases_partition_the_cycle() {
    let w = Cycle::builtin("wltc_class2").unwrap().stats();
    let names: Vec<&str> = w.phases.iter().map(|p| p.name()).collect();
    assert_eq!(names, ["low", "medium", "high", "extra_high"]);
    assert_partition(&w);
    let u = Cycle::builtin("udds").unwrap().stats();
    let names: Vec<&str> = u.phases.iter().map(|p| p.name()).collect();
    assert_eq!(names, ["bag_1", "bag_2"]);
    assert_partition(&u);
    assert!(Cycle::builtin("hwfet").unwrap().stats().phases.is_empty());
}

/// The bags of 40 CFR 86.137: 0–505 s and 505–1369 s. Bag 1 is the FTP-75's first phase, whose
/// published length is 3.59 mi (5.78 km); UDDS's 17 stops fall 5 in bag 1 and 12 in bag 2,
/// counted independently here from the samples.
#[test]
fn udds_bags_are_the_regulations() {
    let c = Cycle::builtin("udds").unwrap();
    let s = c.stats();
    let (b1, b2) = (&s.phases[0], &s.phases[1]);
    assert_eq!((b1.start_s, b1.end_s), (0.0, UDDS_BAGS[0].1));
    assert_eq!((b2.start_s, b2.end_s), (UDDS_BAGS[0].1, UDDS_BAGS[1].1));
    assert_eq!((b1.stats.duration_s, b2.stats.duration_s), (505.0, 864.0));
    let miles = b1.stats.distance_m / 1609.344;
    assert!((miles - 3.59).abs() <= 0.005, "bag 1: {miles} mi");
    let v = c.speed_mps();
    let stops_to = |end: usize| (1..=end).filter(|&i| v[i - 1] > 0.0 && v[i] == 0.0).count();
    assert_eq!(b1.stats.stops, stops_to(505));
    assert_eq!(b2.stats.stops, stops_to(1369) - stops_to(505));
    // A cycle named udds that is not the UDDS's span gets no bags.
    let short = Cycle::new("udds", vec![0.0, 1.0], vec![0.0, 1.0], None).unwrap();
    assert!(short.stats().phases.is_empty());
}

/// The JSON names carry the published units, and the values are converted to them.
#[test]
fn serialized_names_carry_their_units() {
    let s = Cycle::builtin("wltc_class2").unwrap().stats();
    let j = serde_json::to_value(&s).unwrap();
    for (key, want, tol) in [
        ("distance_km", s.distance_km(), 1e-15),
        ("max_speed_kmh", 123.1, 1e-12),
        ("mean_speed_kmh", s.mean_speed_kmh(), 1e-15),
        ("mean_moving_speed_kmh", s.mean_moving_speed_kmh(), 1e-15),
    ] {
        close(key, j[key].as_f64().unwrap(), want, tol);
    }
    for key in [
        "duration_s",
        "idle_share_pct",
        "idle_time_s",
        "moving_time_s",
        "max_accel_mps2",
        "max_decel_mps2",
        "rpa_mps2",
        "stops",
    ] {
        assert!(j[key].is_number(), "{key}: {}", j[key]);
    }
    assert!(
        j.get("distance_m").is_none(),
        "one unit per figure in the JSON"
    );
    let low = &j["phases"][0];
    assert_eq!(low["name"], "low");
    assert_eq!(
        (low["start_s"].as_f64(), low["end_s"].as_f64()),
        (Some(0.0), Some(589.0))
    );
    assert!(low["rpa_mps2"].is_number() && low["checksum_kmh"].is_number());
    assert!(
        low.get("phases").is_none(),
        "a phase has no phases of its own"
    );
    println!("{}", serde_json::to_string_pretty(&j).unwrap());
}
