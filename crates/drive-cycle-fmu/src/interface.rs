// The variables the drive-cycle binding implements: name, type, causality, variability.
//
// `build.rs` includes this file and checks `modelDescription/modelDescription.xml` against it, so
// the build fails, naming the variable, when the XML and the binding disagree.

/// `(name, type, causality, variability)` of every variable of the FMU.
pub const EXPECTED_VARIABLES: &[(&str, &str, &str, &str)] = &[
    ("cycle", "Integer", "parameter", "fixed"),
    ("t_end", "Real", "calculatedParameter", "fixed"),
    ("v_ref", "Real", "output", "continuous"),
    ("a_ref", "Real", "output", "discrete"),
    ("theta_ref", "Real", "output", "discrete"),
    ("done", "Boolean", "output", "discrete"),
];
