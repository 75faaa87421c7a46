//! A general FMI 2.0 Co-Simulation importer.
