//! The packaged FMU loads through our loader and follows the closed-form solution.
mod common;

use fmi2_loader::Fmu;

#[test]
fn packaged_fmu_runs_through_the_loader() {
    let fmu = Fmu::open(common::fmu()).expect("open the FMU");
    assert_eq!(
        fmu.model_description()
            .co_simulation
            .as_ref()
            .unwrap()
            .model_identifier,
        "VehicleBody"
    );
    let mut inst = fmu.instantiate("smoke", false).expect("instantiate");
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.set_real_by_name("F_traction", 2000.0).unwrap();
    let h = 0.5;
    let mut t = 0.0;
    for _ in 0..40 {
        inst.do_step(t, h, true).unwrap();
        t += h;
    }
    let v = inst.get_real_by_name("v").unwrap();
    // Closed form from rest: v = v_T tanh(t sqrt(alpha beta)), written here from the physics.
    let (m, g, cr, k) = (1524.0_f64, 9.81, 0.013, 0.5 * 1.202 * 0.31 * 2.26);
    let alpha = (2000.0 - cr * m * g) / m;
    let beta = k / m;
    let expected = (alpha / beta).sqrt() * (t * (alpha * beta).sqrt()).tanh();
    assert!(
        (v - expected).abs() <= 1e-12 * expected,
        "v = {v}, expected {expected}"
    );
}
