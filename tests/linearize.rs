//! Linearization: the FMU's analytic directional derivatives against finite differences of its
//! own outputs, the state-space model against them, and the linear step response against the
//! nonlinear FMU.
mod common;

use fmi2_loader::{Fmu, Instance, VariableType};
use vehicle_linearize::{linearize, linearize_in_wind, operating_point, operating_point_in_wind};
use vehicle_physics::Params;

const INPUTS: [&str; 4] = ["F_traction", "F_brake", "theta", "v_wind"];
const OUTPUTS: [&str; 9] = vehicle_verify::driver::PlantOutputs::NAMES;

/// An initialized instance at speed `v0` with the given inputs.
fn instance(fmu: &Fmu, v0: f64, inputs: [f64; 4], clip: bool) -> Instance {
    instance_with(fmu, &Params::default(), v0, inputs, clip)
}

/// [`instance`] with the parameters `p`.
fn instance_with(fmu: &Fmu, p: &Params, v0: f64, inputs: [f64; 4], clip: bool) -> Instance {
    let mut inst = fmu.instantiate("lin", false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    for (name, x) in Params::NAMES.into_iter().zip(p.to_array()) {
        inst.set_real_by_name(name, x).unwrap();
    }
    inst.set_real_by_name("v0", v0).unwrap();
    inst.set_boolean_by_name("clip_to_limits", clip).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    set_inputs(&mut inst, inputs);
    inst
}

fn set_inputs(inst: &mut Instance, u: [f64; 4]) {
    for (name, x) in INPUTS.iter().zip(u) {
        inst.set_real_by_name(name, x).unwrap();
    }
}

fn vrs(inst: &Instance, names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| inst.value_reference(n, VariableType::Real).unwrap())
        .collect()
}

/// The road load with its extensions: a rotating mass and a linear term.
fn extended() -> Params {
    Params {
        m_rot: 80.0,
        f1: 15.0,
        ..Params::default()
    }
}

/// The FMU's directional derivatives of the Reals `outs` along input `col` of [`INPUTS`].
fn derivatives_along(inst: &mut Instance, outs: &[u32], col: usize) -> Vec<f64> {
    let in_vr = vrs(inst, &INPUTS);
    let mut seed = [0.0; 4];
    seed[col] = 1.0;
    inst.get_directional_derivative(outs, &in_vr, &seed)
        .unwrap()
}

/// For each input (all cases keep both neighbours of a central difference inside the inputs'
/// ranges: forces > 0), the FMU's directional derivative of every output against the central finite
/// difference of the same outputs, read back from the FMU after setting the perturbed input.
#[test]
fn directional_derivatives_match_finite_differences() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let extended = extended();
    let paper = Params::default();
    let cases = [
        (&paper, 20.0, [800.0, 50.0, 0.0, 0.0], false),
        (&paper, 5.0, [1500.0, 20.0, 0.08, 0.0], false),
        (&paper, 30.0, [10.0, 2000.0, -0.05, 0.0], false),
        (&paper, -3.0, [100.0, 300.0, 0.12, 0.0], false),
        (&paper, 15.0, [2000.0, 200.0, 0.03, 0.0], true),
        (&paper, 40.0, [3000.0, 8000.0, 0.0, 0.0], true), // both clipped: derivative 0 through the limits
        (&paper, 0.0, [100.0, 5.0, 0.0, 0.0], false),     // held by rolling resistance
        (&paper, 0.0, [10.0, 3000.0, 0.1, 0.0], false),   // held by the brake on a slope
        (&paper, 0.0, [2500.0, 100.0, 0.0, 0.0], false),  // moving off
        (&extended, 20.0, [800.0, 50.0, 0.0, 6.0], false), // headwind
        (&extended, 5.0, [1500.0, 20.0, 0.08, -12.0], false), // tailwind faster than the car
        (&extended, -3.0, [100.0, 300.0, 0.12, 4.0], false), // rolling back in a headwind
        (&paper, 0.0, [100.0, 5.0, 0.0, 8.0], false),     // held against a headwind by rolling
        (&extended, 0.0, [10.0, 3000.0, 0.1, -9.0], false), // held by the brake in a tailwind
        (&extended, 0.0, [0.0, 5.0, 0.0, -40.0], false),  // a gale pushes the parked car off
    ];
    let mut worst: f64 = 0.0;
    for (p, v0, u, clip) in cases {
        let mut inst = instance_with(&fmu, p, v0, u, clip);
        let out_vr = vrs(&inst, &OUTPUTS);
        for col in 0..INPUTS.len() {
            let dd = derivatives_along(&mut inst, &out_vr, col);
            let h = match col {
                2 => 1e-7,
                3 => 1e-5,
                _ => 1e-3,
            };
            let mut up = u;
            up[col] += h;
            let mut dn = u;
            dn[col] -= h;
            set_inputs(&mut inst, up);
            let yu = inst.get_real(&out_vr).unwrap();
            set_inputs(&mut inst, dn);
            let yd = inst.get_real(&out_vr).unwrap();
            set_inputs(&mut inst, u);
            for (k, name) in OUTPUTS.iter().enumerate() {
                // At zero air speed `q|q|` has no second derivative: the central difference
                // of the drag is `k h`, not 0, so there the exact derivative 0 is checked as such.
                if col == 3 && v0 + u[3] == 0.0 {
                    assert!(
                        dd[k].abs() <= 1e-12,
                        "d{name}/dv_wind at zero air speed: {}",
                        dd[k]
                    );
                    continue;
                }
                let fd = (yu[k] - yd[k]) / (2.0 * h);
                let err = (dd[k] - fd).abs() / fd.abs().max(1e-3);
                worst = worst.max(err);
                assert!(
                    err <= 1e-6,
                    "d{name}/d{} at v0 = {v0}, u = {u:?}, clip = {clip}, {p:?}: analytic {} vs FD {fd}",
                    INPUTS[col],
                    dd[k]
                );
            }
        }
    }
    eprintln!("worst relative difference analytic vs finite differences: {worst:.2e}");
}

#[test]
fn directional_derivative_is_refused_where_not_differentiable() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let p = Params::default();
    let roll = p.cr * p.m * p.g;
    // Standstill with the driving force exactly at brake + rolling resistance.
    let mut inst = instance(&fmu, 0.0, [roll + 100.0, 100.0, 0.0, 0.0], false);
    let out_vr = vrs(&inst, &["a"]);
    let in_vr = vrs(&inst, &["F_traction"]);
    let err = inst
        .get_directional_derivative(&out_vr, &in_vr, &[1.0])
        .unwrap_err();
    assert!(format!("{err}").contains("fmi2Error"), "{err}");
    // Asking for the derivative of an input (not an unknown) is refused too.
    let err = inst
        .get_directional_derivative(&in_vr, &in_vr, &[1.0])
        .unwrap_err();
    assert!(format!("{err}").contains("fmi2Error"), "{err}");
}

/// The state-space B and D rows of `a` are the FMU's derivatives at the trim point, and A's
/// da/dv is the finite difference of the FMU's `a` over its initial speed.
#[test]
fn state_space_agrees_with_the_fmu() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let extended = extended();
    for (p, v, theta, w) in [
        (Params::default(), 5.0, 0.0, 0.0),
        (Params::default(), 20.0, 0.0, 0.0),
        (Params::default(), 33.0, 0.04, 0.0),
        (Params::default(), 12.0, -0.1, 0.0),
        (extended, 20.0, 0.0, 7.0),
        (extended, 12.0, 0.03, -5.0),
    ] {
        let l = linearize_in_wind(&p, v, theta, w).unwrap();
        let op = operating_point_in_wind(&p, v, theta, w);
        let u = [op.f_traction_n, op.f_brake_n, theta, w];
        let mut inst = instance_with(&fmu, &p, v, u, false);
        // At the trim point the car neither accelerates nor decelerates.
        assert!(inst.get_real_by_name("a").unwrap().abs() < 1e-12);
        let a_vr = vrs(&inst, &["a"]);
        for col in 0..INPUTS.len() {
            let dd = derivatives_along(&mut inst, &a_vr, col)[0];
            assert!((l.b[(1, col)] - dd).abs() <= 1e-12 * dd.abs().max(1e-12));
            assert!((l.d[(2, col)] - dd).abs() <= 1e-12 * dd.abs().max(1e-12));
        }
        let h = 1e-4 * v;
        let a_at = |v0: f64| {
            let mut i = instance_with(&fmu, &p, v0, u, false);
            i.get_real_by_name("a").unwrap()
        };
        let fd = (a_at(v + h) - a_at(v - h)) / (2.0 * h);
        assert!(
            (l.a[(1, 1)] - fd).abs() <= 1e-6 * fd.abs(),
            "da/dv {} vs FD {fd}",
            l.a[(1, 1)]
        );
    }
}

/// A small traction step from trim: the linear response K dF (1 - exp(-t/tau)) against the
/// nonlinear FMU. The mismatch is second order in dF, so relative to the response it shrinks in
/// proportion to the step.
#[test]
fn linear_step_response_converges_to_the_fmu() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let p = Params::default();
    let v = 20.0;
    let l = linearize(&p, v, 0.0).unwrap();
    let op = operating_point(&p, v, 0.0);
    let mut rel_errors = vec![];
    for df in [100.0, 10.0, 1.0] {
        let mut inst = instance(&fmu, v, [op.f_traction_n + df, 0.0, 0.0, 0.0], false);
        let (mut t, h) = (0.0, 1.0);
        let mut worst: f64 = 0.0;
        let mut peak: f64 = 0.0;
        while t < 3.0 * l.time_constant_s {
            inst.do_step(t, h, true).unwrap();
            t += h;
            let dv_fmu = inst.get_real_by_name("v").unwrap() - v;
            let dv_lin = l.gain_mps_per_n * df * (1.0 - (-t / l.time_constant_s).exp());
            worst = worst.max((dv_fmu - dv_lin).abs());
            peak = peak.max(dv_lin.abs());
        }
        rel_errors.push(worst / peak);
    }
    eprintln!("relative step-response mismatch for dF = 100, 10, 1 N: {rel_errors:?}");
    assert!(rel_errors[1] < 0.02, "{rel_errors:?}");
    for w in rel_errors.windows(2) {
        assert!(
            w[1] < 0.2 * w[0],
            "mismatch does not shrink with the step: {rel_errors:?}"
        );
    }
}
