//! The input policy through our loader on the packaged FMU (README, C API behaviour): a finite
//! input outside its [min, max] is clipped, with fmi2Warning and one logStatusWarning message
//! per variable per run; NaN and infinities stay fmi2Error and change nothing; parameters out
//! of range stay refused; F_traction is signed.
mod common;

use fmi2_loader::{Fmu, Instance};
use fmi2_sys::{fmi2Status, fmi2ValueReference};
use std::f64::consts::FRAC_PI_2;

fn vr(inst: &Instance, name: &str) -> fmi2ValueReference {
    inst.model_description()
        .variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// fmi2SetReal of one value, with the raw status (the loader's `set_real` folds fmi2Warning
/// into success).
fn set(inst: &mut Instance, name: &str, x: f64) -> fmi2Status {
    let r = vr(inst, name);
    inst.with_raw(|f, c| unsafe { (f.fmi2SetReal)(c, &r, 1, &x) })
}

fn get(inst: &mut Instance, name: &str) -> f64 {
    let r = vr(inst, name);
    inst.get_real(&[r]).unwrap()[0]
}

fn initialized(fmu: &Fmu, name: &str) -> Instance {
    let mut inst = fmu.instantiate(name, false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real_by_name("v0", 10.0).unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.take_log();
    inst
}

fn warnings(inst: &Instance) -> Vec<String> {
    inst.take_log()
        .into_iter()
        .filter(|m| m.status == fmi2Status::fmi2Warning)
        .map(|m| {
            assert_eq!(m.category, "logStatusWarning", "{m}");
            m.message
        })
        .collect()
}

#[test]
fn an_input_below_its_minimum_is_clipped_with_one_warning_per_run() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let mut inst = initialized(&fmu, "clip");
    let mut t = 0.0;
    for k in 0..20 {
        let want = if k == 0 {
            fmi2Status::fmi2Warning
        } else {
            fmi2Status::fmi2OK
        };
        assert_eq!(set(&mut inst, "F_brake", -5.0), want, "step {k}");
        inst.do_step(t, 0.1, true).unwrap();
        t += 0.1;
    }
    let w = warnings(&inst);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("fmi2SetReal: F_brake = -5 is outside its range [0, inf]; clipped to 0"),
        "{w:?}"
    );
    // The state is consistent: the clipped value is the one stored, applied and stepped with.
    assert_eq!(get(&mut inst, "F_brake"), 0.0);
    assert_eq!(get(&mut inst, "F_brake_applied"), 0.0);
    let mut coast = initialized(&fmu, "coast");
    let mut t = 0.0;
    for _ in 0..20 {
        coast.do_step(t, 0.1, true).unwrap();
        t += 0.1;
    }
    for name in ["v", "x"] {
        assert_eq!(
            get(&mut inst, name).to_bits(),
            get(&mut coast, name).to_bits(),
            "{name}: a clipped brake is no brake"
        );
    }
    // Another variable warns on its own; after fmi2Reset the first warns again.
    assert_eq!(set(&mut inst, "theta", 2.0), fmi2Status::fmi2Warning);
    assert_eq!(get(&mut inst, "theta"), FRAC_PI_2);
    assert_eq!(set(&mut inst, "theta", -7.0), fmi2Status::fmi2OK);
    assert_eq!(get(&mut inst, "theta"), -FRAC_PI_2);
    assert_eq!(warnings(&inst).len(), 1);
    inst.reset().unwrap();
    assert_eq!(set(&mut inst, "F_brake", -1e-12), fmi2Status::fmi2Warning);
    assert_eq!(warnings(&inst).len(), 1);
}

#[test]
fn several_inputs_in_one_call_each_warn_once() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let mut inst = initialized(&fmu, "several");
    let vrs = [
        vr(&inst, "F_brake"),
        vr(&inst, "theta"),
        vr(&inst, "F_brake"),
    ];
    let xs = [-1.0, 3.0, -2.0];
    let got = inst.with_raw(|f, c| unsafe { (f.fmi2SetReal)(c, vrs.as_ptr(), 3, xs.as_ptr()) });
    assert_eq!(got, fmi2Status::fmi2Warning);
    let w = warnings(&inst);
    assert_eq!(w.len(), 2, "one per variable: {w:?}");
    assert!(
        w[0].contains("F_brake = -1") && w[1].contains("theta = 3"),
        "{w:?}"
    );
}

#[test]
fn non_finite_inputs_and_out_of_range_parameters_are_still_refused() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let mut inst = initialized(&fmu, "refuse");
    assert_eq!(set(&mut inst, "F_brake", 100.0), fmi2Status::fmi2OK);
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(set(&mut inst, "F_brake", x), fmi2Status::fmi2Error, "{x}");
        assert_eq!(get(&mut inst, "F_brake"), 100.0, "{x}: unchanged");
    }
    // A NaN beside a value to clip: nothing is set, nothing warned.
    let vrs = [vr(&inst, "theta"), vr(&inst, "F_brake")];
    let xs = [3.0, f64::NAN];
    let got = inst.with_raw(|f, c| unsafe { (f.fmi2SetReal)(c, vrs.as_ptr(), 2, xs.as_ptr()) });
    assert_eq!(got, fmi2Status::fmi2Error);
    assert_eq!(get(&mut inst, "theta"), 0.0);
    assert!(warnings(&inst).is_empty());
    // Tunable parameters are not clipped.
    assert_eq!(set(&mut inst, "F_brake_max", -1.0), fmi2Status::fmi2Error);
    assert_eq!(get(&mut inst, "F_brake_max"), 7460.0);
    let mut fresh = fmu.instantiate("early", false).unwrap();
    assert_eq!(set(&mut fresh, "Cr", -0.01), fmi2Status::fmi2Error);
}

/// F_traction is a signed force: engine braking decelerates the car as a force, with fmi2OK and
/// no warning, exactly as the physics integrates it.
#[test]
fn negative_traction_is_a_force_not_an_error() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let mut inst = initialized(&fmu, "engine braking");
    assert_eq!(set(&mut inst, "F_traction", -800.0), fmi2Status::fmi2OK);
    inst.do_step(0.0, 2.0, true).unwrap();
    assert!(warnings(&inst).is_empty());
    let p = vehicle_physics::Params::default();
    let u = vehicle_physics::Inputs {
        f_traction: -800.0,
        f_brake: 0.0,
        theta: 0.0,
        v_wind: 0.0,
    };
    let s = vehicle_physics::advance(&p, &u, vehicle_physics::State { x: 0.0, v: 10.0 }, 2.0);
    assert_eq!(get(&mut inst, "v").to_bits(), s.v.to_bits());
    assert_eq!(get(&mut inst, "x").to_bits(), s.x.to_bits());
    assert_eq!(get(&mut inst, "F_traction_applied"), -800.0);
}
