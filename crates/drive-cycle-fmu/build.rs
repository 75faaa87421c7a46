//! Generates the FMU's variable table from `modelDescription/modelDescription.xml`, after checking
//! it against the variables the binding implements (`src/interface.rs`).

include!("src/interface.rs");

fn main() {
    fmi2_export::build::generate(EXPECTED_VARIABLES);
}
