//! The closed loop through the packaged FMU, and the driver on the physics directly.
mod common;

use drive_cycles::Cycle;
use fmi2_loader::Fmu;
use vehicle_physics::Limits;
use vehicle_physics::Params;
use vehicle_verify::driver::{self, Binding, Driver, DriverConfig, ModelPlant, Trace};
use vehicle_verify::{
    self as verify, BindingEpisode, BindingSummary, CsvStep, epa, fmu_plant, plot, report,
};

fn fmu() -> Fmu {
    Fmu::open(common::fmu()).expect("open the packaged FMU")
}

#[test]
fn all_three_cycles_track_within_the_epa_tolerance_with_the_default_parameters() {
    let fmu = fmu();
    let resolved = fmu_plant::resolve(&fmu, &[]).unwrap();
    assert_eq!(resolved.params, Params::default());
    assert_eq!(resolved.limits, Limits::default());
    for cycle in Cycle::builtins() {
        let r = verify::verify_cycle(
            &fmu,
            &resolved,
            &cycle,
            verify::DEFAULT_STEP_S,
            false,
            CsvStep::Samples,
        )
        .unwrap();
        let cl = &r.closed_loop;
        assert!(
            cl.epa.violations.is_empty(),
            "{}: {:?}",
            r.key,
            cl.epa.violations
        );
        assert!(cl.max_error_kmh < 0.01, "{}: {}", r.key, cl.max_error_kmh);
        assert!(cl.j2951.rmsse_kmh() < 0.01, "{}: {:?}", r.key, cl.j2951);
        assert!(cl.j2951.iwr_pct.abs() < 0.1 && cl.j2951.eer_pct.abs() < 0.1);
        assert!(cl.peak_traction_n <= 2500.0 && cl.peak_brake_n <= 7460.0);
        assert!(
            (cl.distance_m - cl.cycle_distance_m).abs() < 1.0,
            "{}",
            r.key
        );
        let steps = driver::grid_len(cycle.start_s(), cycle.end_s(), verify::DEFAULT_STEP_S);
        assert_eq!(cl.steps, steps);
        assert!(r.trace.len() * 10 < steps, "{}: keeps a few rows", r.key);
        if r.key == "udds" {
            // Demand 2501.3 N at 455 s is a finding, not a failure: the closed loop rides the
            // limit for a fraction of a second and stays on track, so the car drives the cycle.
            assert!(r.pass(), "{:?}", r.reasons());
            assert_eq!(r.findings().len(), 1, "{:?}", r.findings());
            let f = &r.findings()[0];
            assert_eq!(f.limit, vehicle_verify::demand::LimitKind::Traction);
            assert_eq!(f.t_s, 455.0);
            assert!((f.by_n.unwrap() - 1.256).abs() < 1e-3, "{f:?}");
            assert_eq!(f.binding_s, cl.binding.traction_s);
            assert!(cl.binding.traction_s > 0.0 && cl.binding.traction_s < 1.0);
            // Under --strict the same finding fails the cycle.
            let strict =
                verify::verify_cycle(&fmu, &resolved, &cycle, 0.1, true, CsvStep::Samples).unwrap();
            assert!(!strict.pass());
            assert!(strict.reasons()[0].starts_with("--strict: demand peak traction 2501.3 N"));
            assert_eq!(cl.peak_traction_n, 2500.0);
            let at = &r.at_demand_peak;
            assert!(at.episodes.iter().any(|e| e.limit == Binding::Traction));
            assert!(at.min_epa_margin_kmh > 0.0);
        } else {
            assert!(r.pass(), "{}: {:?}", r.key, r.reasons());
            assert!(r.findings().is_empty(), "{}: {:?}", r.key, r.findings());
            assert_eq!(
                cl.binding.traction_s + cl.binding.power_s + cl.binding.brake_s,
                0.0
            );
        }
    }
}

#[test]
fn the_printed_cr_fails_and_says_why() {
    let fmu = fmu();
    let sets = [("Cr".to_string(), "0.31".to_string())];
    let resolved = fmu_plant::resolve(&fmu, &sets).unwrap();
    assert_eq!(
        resolved.params.cr, 0.31,
        "the demand model uses the FMU's value"
    );
    let cycle = Cycle::builtin("hwfet").unwrap();
    let r = verify::verify_cycle(&fmu, &resolved, &cycle, 0.1, false, CsvStep::All).unwrap();
    assert!(!r.pass());
    let all = r.reasons().join("\n");
    assert!(all.contains("cannot drive"), "{all}");
    assert!(
        all.contains("= 4635 N, reach the 2500 N traction limit"),
        "{all}"
    );
    assert!(all.contains("EPA tolerance violation"), "{all}");
    // The car cannot move off: traction binds all the time, the FMU stays at standstill.
    assert!(r.trace.out.iter().all(|o| o.v == 0.0));
    assert!(r.closed_loop.binding.traction_s > 700.0);
}

/// The binding summary as it was written for a whole trace: a scan of its commands.
fn binding_by_scan(tr: &Trace) -> BindingSummary {
    let mut s = BindingSummary::default();
    let mut open: Option<BindingEpisode> = None;
    for (c, t) in tr.cmd.iter().zip(tr.t.windows(2)) {
        if c.binding == Binding::None && open.is_none() {
            continue; // Nothing binds and no episode ends: the common row adds nothing.
        }
        let (t0, t1) = (t[0], t[1]);
        let dt = t1 - t0;
        let excess = match c.binding {
            Binding::None => 0.0,
            Binding::Traction | Binding::Power => c.f_request - c.f_traction,
            Binding::Brake => -c.f_request - c.f_brake,
        };
        match c.binding {
            Binding::None => {}
            Binding::Traction => s.traction_s += dt,
            Binding::Power => s.power_s += dt,
            Binding::Brake => s.brake_s += dt,
        }
        match (&mut open, c.binding) {
            (Some(e), b) if e.limit == b => {
                e.end_s = t1;
                e.max_excess_n = e.max_excess_n.max(excess);
            }
            (_, b) => {
                if let Some(e) = open.take() {
                    s.episodes.push(e);
                }
                if b != Binding::None {
                    open = Some(BindingEpisode {
                        limit: b,
                        start_s: t0,
                        end_s: t1,
                        max_excess_n: excess,
                    });
                }
            }
        }
    }
    if let Some(e) = open {
        s.episodes.push(e);
    }
    s
}

/// The tracking error and the peaks as they were written for a whole trace: a scan per figure.
fn tracking_by_scan(tr: &Trace) -> String {
    let n = tr.len();
    let peak = |get: &dyn Fn(usize) -> f64| {
        let (mut best, mut at) = (0.0_f64, tr.t[0]);
        for i in 0..n {
            if get(i) > best {
                (best, at) = (get(i), tr.t[i]);
            }
        }
        (best, at)
    };
    let (mut sq, mut max_e, mut max_e_t) = (0.0, 0.0_f64, tr.t[0]);
    for i in 0..n {
        let e = tr.out[i].v - tr.v_cycle[i];
        sq += e * e;
        if e.abs() > max_e || e.is_nan() {
            (max_e, max_e_t) = (e.abs(), tr.t[i]);
        }
    }
    format!(
        "{:?}",
        (
            (sq / n as f64).sqrt() * 3.6,
            max_e * 3.6,
            max_e_t,
            peak(&|i| tr.out[i].f_traction_applied),
            peak(&|i| tr.out[i].f_brake_applied),
            peak(&|i| tr.out[i].p_traction),
            tr.out[n - 1].x - tr.out[0].x,
        )
    )
}

/// verify rates its closed loop as it runs and keeps a few rows. That must change nothing: the
/// rating is the whole trace's bit for bit, every kept row is the whole trace's row, the CSV
/// picks the same rows, and the plot's series are the whole trace's envelopes. Over cycles with
/// and without a binding limit, EPA excursions and a graded road.
#[test]
fn rating_as_it_runs_is_rating_the_whole_trace() {
    let fmu = fmu();
    let hill = Cycle::from_csv_path(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/cycles/hwfet_hill.csv"
    ))
    .unwrap();
    let heavy = [
        ("m".to_string(), "2600".to_string()),
        ("Cr".to_string(), "0.03".to_string()),
    ];
    let cases = [
        (
            Cycle::builtin("udds").unwrap(),
            0.01,
            CsvStep::Samples,
            &[][..],
        ),
        (
            Cycle::builtin("wltc_class2").unwrap(),
            0.07,
            CsvStep::Every(2.5),
            &[][..],
        ),
        (
            Cycle::builtin("udds").unwrap(),
            0.05,
            CsvStep::Every(30.0),
            &heavy[..],
        ),
        (hill, 0.1, CsvStep::Samples, &heavy[..]),
    ];
    for (cycle, step, csv, sets) in cases {
        let what = format!("{} at {step} s", cycle.name());
        let resolved = fmu_plant::resolve(&fmu, sets).unwrap();
        let r = verify::verify_cycle(&fmu, &resolved, &cycle, step, false, csv).unwrap();
        let (mut whole, tr) = verify::closed_loop(&fmu, &resolved, &cycle, step).unwrap();
        let mut rated = r.closed_loop.clone();
        (rated.runtime_s, whole.runtime_s) = (0.0, 0.0);
        assert_eq!(format!("{rated:?}"), format!("{whole:?}"), "{what}");
        // Against the scans the rating was written as before it streamed (the EPA check and
        // J2951's resampling have their own tests against their definitions).
        assert_eq!(rated.binding, binding_by_scan(&tr), "{what}: binding");
        let c = &rated;
        let tracking = (
            c.rms_error_kmh,
            c.max_error_kmh,
            c.max_error_t_s,
            (c.peak_traction_n, c.peak_traction_t_s),
            (c.peak_brake_n, c.peak_brake_t_s),
            (c.peak_power_w, c.peak_power_t_s),
            c.distance_m,
        );
        assert_eq!(
            format!("{tracking:?}"),
            tracking_by_scan(&tr),
            "{what}: tracking"
        );
        if !sets.is_empty() {
            assert!(!c.binding.episodes.is_empty(), "{what}: a limit binds");
            assert!(!c.epa.violations.is_empty(), "{what}: leaves the band");
        }
        assert_eq!(
            verify::rate_trace(&cycle, &tr, step, &resolved.params, resolved.theta).epa,
            whole.epa,
            "{what}: rate_trace"
        );
        // Every kept row is the whole trace's row at its time.
        let row = |t: &Trace, i: usize| format!("{:?}", (t.t[i], t.v_cycle[i], t.out[i], t.cmd[i]));
        let mut j = 0;
        for i in 0..r.trace.len() {
            while tr.t[j] < r.trace.t[i] {
                j += 1;
            }
            assert_eq!(row(&r.trace, i), row(&tr, j), "{what}: kept row {i}");
        }
        assert!(
            r.trace.len() * 3 < tr.len(),
            "{what}: {} rows kept",
            r.trace.len()
        );
        // Among them, what the plot and the peak context read: each binding stretch's first
        // row, and every row within 5 s of the demand peak.
        for e in &rated.binding.episodes {
            assert!(r.trace.t.contains(&e.start_s), "{what}: {e:?}");
        }
        let near = |t: &[f64]| {
            let peak = r.demand.peak_traction_t_s;
            t.iter().filter(|&&x| (x - peak).abs() <= 5.0).count()
        };
        assert_eq!(
            near(&r.trace.t),
            near(&tr.t),
            "{what}: around the demand peak"
        );
        // The CSV's rows, from the kept rows and from the whole trace.
        let mut full = r.clone();
        full.trace = tr.clone();
        let (a, b) = (report::csv_rows(&r, csv), report::csv_rows(&full, csv));
        assert_eq!(a.len(), b.len(), "{what}: CSV rows");
        for (&i, &k) in a.iter().zip(&b) {
            assert_eq!(row(&r.trace, i), row(&tr, k), "{what}: CSV row");
        }
        // The plot's series, against the whole trace's envelopes.
        let (t0, t1) = (cycle.start_s(), cycle.end_s());
        let env = |y: Vec<f64>| plot::envelope(&tr.t, &y, t0, t1, plot::COLUMNS);
        let v: Vec<f64> = tr.out.iter().map(|o| o.v * 3.6).collect();
        let e: Vec<f64> = tr
            .out
            .iter()
            .zip(&tr.v_cycle)
            .map(|(o, c)| (o.v - c) * 3.6)
            .collect();
        let f: Vec<f64> = tr
            .out
            .iter()
            .map(|o| o.f_traction_applied - o.f_brake_applied)
            .collect();
        // (Compared as booleans: the series have thousands of points.)
        assert!(r.plot.v_fmu_kmh == env(v), "{what}: plot speed");
        assert!(r.plot.error_kmh == env(e), "{what}: plot error");
        assert!(r.plot.applied_n == env(f.clone()), "{what}: plot force");
        let fold = |init: f64, g: fn(f64, f64) -> f64| {
            f.iter()
                .filter(|x| x.is_finite())
                .fold(init, |a, &b| g(a, b))
        };
        assert_eq!(
            r.plot.applied_range_n,
            (fold(0.0, f64::min), fold(0.0, f64::max)),
            "{what}"
        );
    }
}

#[test]
fn other_communication_steps_track_too() {
    let fmu = fmu();
    let resolved = fmu_plant::resolve(&fmu, &[]).unwrap();
    let cycle = Cycle::builtin("wltc_class2").unwrap();
    for step in [0.1, 0.5, 1.0] {
        let (cl, tr) = verify::closed_loop(&fmu, &resolved, &cycle, step).unwrap();
        assert!(
            cl.epa.violations.is_empty(),
            "step {step}: {:?}",
            cl.epa.violations
        );
        assert_eq!(tr.t.last(), Some(&1800.0));
        assert!(cl.max_error_kmh < 0.5, "step {step}: {}", cl.max_error_kmh);
    }
}

#[test]
fn the_fmu_and_the_physics_give_the_same_closed_loop() {
    let fmu = fmu();
    let resolved = fmu_plant::resolve(&fmu, &[]).unwrap();
    let cycle = Cycle::builtin("udds").unwrap();
    let (_, tr_fmu) = verify::closed_loop(&fmu, &resolved, &cycle, 0.05).unwrap();
    let p = Params::default();
    let mut plant = ModelPlant::new(p, 0.0);
    let mut d = Driver::new(
        DriverConfig::for_mass_and_step(p.m, 0.05),
        p,
        0.0,
        Limits::default(),
    );
    let mut tr = Trace::default();
    driver::run(&mut plant, &mut d, &cycle, 0.05, &mut tr).unwrap();
    assert_eq!(tr.len(), tr_fmu.len());
    for (a, b) in tr.out.iter().zip(&tr_fmu.out) {
        assert_eq!(a.v, b.v, "the FMU is model::advance behind the C API");
        assert_eq!(a.f_traction_applied, b.f_traction_applied);
    }
}

#[test]
fn the_pi_corrects_a_driver_whose_model_is_wrong() {
    // The plant is 10 % heavier with 50 % more rolling resistance than the driver assumes: the
    // feedforward is off by up to ~10 %, and the PI keeps the car within the EPA tolerance.
    let assumed = Params::default();
    let actual = Params {
        m: 1.1 * assumed.m,
        cr: 1.5 * assumed.cr,
        ..assumed
    };
    let limits = Limits {
        f_traction_max: 4000.0,
        ..Limits::default()
    };
    for name in ["udds", "hwfet", "wltc_class2"] {
        let cycle = Cycle::builtin(name).unwrap();
        let mut plant = ModelPlant::new(actual, 0.0);
        let mut d = Driver::new(DriverConfig::for_mass(assumed.m), assumed, 0.0, limits);
        let mut tr = Trace::default();
        driver::run(&mut plant, &mut d, &cycle, 0.01, &mut tr).unwrap();
        let v: Vec<f64> = tr.out.iter().map(|o| o.v).collect();
        let r = epa::check(&cycle, &tr.t, &v, epa::Tolerance::default());
        assert!(r.violations.is_empty(), "{name}: {:?}", r.violations);
        assert!(
            r.min_margin_mps > 0.3,
            "{name}: margin {}",
            r.min_margin_mps
        );
    }
}

#[test]
fn a_bad_set_gets_a_clear_error() {
    let fmu = fmu();
    let err = |k: &str, v: &str| {
        fmu_plant::resolve(&fmu, &[(k.to_string(), v.to_string())])
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        err("Crr", "0.01"),
        "--set Crr: the FMU has no variable named \"Crr\"; did you mean \"Cr\"?"
    );
    assert!(err("cr", "0.01").ends_with("did you mean \"Cr\"?"));
    assert!(err("Cr", "abc").contains("\"abc\" is not a valid Real value for Cr"));
    let e = err("m", "-5");
    assert!(e.contains("the FMU refused") && e.contains("m"), "{e}");
    assert!(err("F_traction", "100").contains("commanded by the driver"));
    assert!(err("v", "1").contains("not a parameter"));
    // theta, a constant slope, is accepted: 2 % grade uphill.
    let r = fmu_plant::resolve(&fmu, &[("theta".into(), "0.02".into())]).unwrap();
    assert_eq!(r.theta, 0.02);
}
