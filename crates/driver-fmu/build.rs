//! Generates the FMU's Rust interface from `modelDescription/modelDescription.xml`, its one
//! declaration: the variable table, the constants and the typed views (fmi2_export::build).

fn main() {
    fmi2_export::build::generate();
}
