//! The FMI 2.0 model description: one set of types for every side of the standard.
//!
//! - Always: the enums of `<ScalarVariable>` ([`Causality`], [`Variability`], [`Initial`],
//!   [`VariableType`]) with their XML keywords. The export glue's variable table uses these, so an
//!   FMU's binary carries them and nothing more.
//! - Feature `xml` (default): [`ModelDescription`], the typed `modelDescription.xml` parsed with
//!   quick-xml and serde, and [`ModelDescriptionError`]. `build.rs` of an FMU reads its own XML
//!   with it; the loader reads foreign FMUs with it.

use std::fmt;

/// The base type of a variable, which selects the `fmi2Get/SetXxx` function family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VariableType {
    Real,
    Integer,
    Boolean,
    String,
    /// Accessed with `fmi2Get/SetInteger`.
    Enumeration,
}

impl VariableType {
    /// The `fmi2Get/SetXxx` family this type is accessed with (Enumeration uses Integer).
    pub fn access_type(self) -> VariableType {
        match self {
            VariableType::Enumeration => VariableType::Integer,
            t => t,
        }
    }
}

impl VariableType {
    /// The element name in the XML (`"Real"`, `"Integer"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            VariableType::Real => "Real",
            VariableType::Integer => "Integer",
            VariableType::Boolean => "Boolean",
            VariableType::String => "String",
            VariableType::Enumeration => "Enumeration",
        }
    }
}

impl fmt::Display for VariableType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    #[default]
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The XML keyword of each causality.
pub const CAUSALITIES: &[(&str, Causality)] = &[
    ("parameter", Causality::Parameter),
    ("calculatedParameter", Causality::CalculatedParameter),
    ("input", Causality::Input),
    ("output", Causality::Output),
    ("local", Causality::Local),
    ("independent", Causality::Independent),
];
pub const VARIABILITIES: &[(&str, Variability)] = &[
    ("constant", Variability::Constant),
    ("fixed", Variability::Fixed),
    ("tunable", Variability::Tunable),
    ("discrete", Variability::Discrete),
    ("continuous", Variability::Continuous),
];
pub const INITIALS: &[(&str, Initial)] = &[
    ("exact", Initial::Exact),
    ("approx", Initial::Approx),
    ("calculated", Initial::Calculated),
];

impl Causality {
    /// The keyword of the XML (`"parameter"`, `"input"`, ...).
    pub fn name(self) -> &'static str {
        keyword(CAUSALITIES, self)
    }
}

impl Variability {
    /// The keyword of the XML (`"fixed"`, `"continuous"`, ...).
    pub fn name(self) -> &'static str {
        keyword(VARIABILITIES, self)
    }
}

impl Initial {
    /// The keyword of the XML (`"exact"`, `"approx"`, `"calculated"`).
    pub fn name(self) -> &'static str {
        keyword(INITIALS, self)
    }
}

fn keyword<T: PartialEq + Copy>(table: &[(&'static str, T)], value: T) -> &'static str {
    table
        .iter()
        .find(|(_, t)| *t == value)
        .map(|(k, _)| *k)
        .expect("every variant has a keyword")
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Variability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(feature = "xml")]
pub mod error;
#[cfg(feature = "xml")]
pub mod model_description;

#[cfg(feature = "xml")]
pub use error::ModelDescriptionError;
#[cfg(feature = "xml")]
pub use model_description::*;
