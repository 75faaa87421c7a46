//! Generates the FMU's Rust interface from `modelDescription/modelDescription.xml`, its one
//! declaration: the variable table, the slot and value-reference constants, and the typed views
//! (`vars::Inputs`, `vars::Parameters`, `vars::States`, `vars::Outputs`) the binding reads and
//! writes (fmi2_export::build).

fn main() {
    fmi2_export::build::generate();
}
