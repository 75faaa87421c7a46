//! Generates the FMU's variable table from `modelDescription/modelDescription.xml` (the single
//! source of truth for the variables), after checking it against the variables the binding
//! implements (`src/interface.rs`). Any disagreement fails the build, naming the variable.

include!("src/interface.rs");

fn main() {
    fmi2_export::build::generate(EXPECTED_VARIABLES);
}
