// The variables the vehicle binding implements: name, type, causality, variability.
//
// `build.rs` includes this file and checks `modelDescription/modelDescription.xml` against it, so
// the build fails, naming the variable, when the XML and the model disagree. Adding a variable
// means adding it here, in the XML, and in `src/lib.rs`.

/// `(name, type, causality, variability)` of every variable of the FMU.
pub const EXPECTED_VARIABLES: &[(&str, &str, &str, &str)] = &[
    ("F_traction", "Real", "input", "continuous"),
    ("F_brake", "Real", "input", "continuous"),
    ("theta", "Real", "input", "continuous"),
    ("m", "Real", "parameter", "fixed"),
    ("g", "Real", "parameter", "fixed"),
    ("Cr", "Real", "parameter", "fixed"),
    ("rho_a", "Real", "parameter", "fixed"),
    ("A_f", "Real", "parameter", "fixed"),
    ("C_d", "Real", "parameter", "fixed"),
    ("v0", "Real", "parameter", "fixed"),
    ("x0", "Real", "parameter", "fixed"),
    ("F_traction_max", "Real", "parameter", "tunable"),
    ("F_brake_max", "Real", "parameter", "tunable"),
    ("P_traction_max", "Real", "parameter", "tunable"),
    ("clip_to_limits", "Boolean", "parameter", "tunable"),
    ("v", "Real", "output", "continuous"),
    ("x", "Real", "output", "continuous"),
    ("a", "Real", "output", "continuous"),
    ("F_aero", "Real", "output", "continuous"),
    ("F_roll", "Real", "output", "continuous"),
    ("F_slope", "Real", "output", "continuous"),
    ("F_traction_applied", "Real", "output", "continuous"),
    ("F_brake_applied", "Real", "output", "continuous"),
    ("P_traction", "Real", "output", "continuous"),
    ("limit_exceeded", "Boolean", "output", "discrete"),
    ("E_traction", "Real", "output", "continuous"),
    ("E_brake", "Real", "output", "continuous"),
    ("E_aero", "Real", "output", "continuous"),
    ("E_roll", "Real", "output", "continuous"),
    ("E_slope", "Real", "output", "continuous"),
    ("v_wind", "Real", "input", "continuous"),
    ("m_rot", "Real", "parameter", "fixed"),
    ("F1", "Real", "parameter", "fixed"),
    ("E_F1", "Real", "output", "continuous"),
    ("P_brake", "Real", "output", "continuous"),
    ("P_aero", "Real", "output", "continuous"),
    ("P_roll", "Real", "output", "continuous"),
    ("P_slope", "Real", "output", "continuous"),
    ("P_F1", "Real", "output", "continuous"),
];
