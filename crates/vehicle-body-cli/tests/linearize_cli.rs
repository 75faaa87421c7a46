//! `vehicle-body linearize --set`: the one `--set` parser, against VehicleBody's model
//! description, and the one name → parameter table.

mod common;

use std::process::Output;

fn linearize(args: &[&str]) -> Output {
    common::cli([&["linearize", "--v", "20", "--json"][..], args].concat())
}

fn trim_force(o: &Output) -> f64 {
    common::assert_ok(o);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    json.pointer("/operating_point/f_traction_n")
        .and_then(serde_json::Value::as_f64)
        .unwrap_or_else(|| panic!("no trim force in {json}"))
}

#[test]
fn set_goes_through_the_one_parser() {
    let base = trim_force(&linearize(&[]));
    let heavier_roll = trim_force(&linearize(&["--set", "Cr=0.026"]));
    // Rolling resistance doubles: the trim force grows by Cr m g = 0.013 * 1524 * 9.81.
    assert!(
        (heavier_roll - base - 0.013 * 1524.0 * 9.81).abs() < 1e-6,
        "{base} -> {heavier_roll}"
    );
    let err = |args: &[&str]| {
        let o = linearize(args);
        assert_eq!(o.status.code(), Some(2));
        String::from_utf8_lossy(&o.stderr).trim().to_owned()
    };
    assert_eq!(
        err(&["--set", "cr=0.02"]),
        "error: --set cr: the FMU has no variable named \"cr\"; did you mean \"Cr\"?"
    );
    assert_eq!(
        err(&["--set", "Cr=low"]),
        "error: --set Cr=low: \"low\" is not a valid Real value for Cr"
    );
    assert_eq!(
        err(&["--set", "F_brake_max=1"]),
        "error: --set F_brake_max: not a parameter of the linear model (m, g, Cr, rho_a, A_f, C_d, \
         m_rot, F1)"
    );
}
