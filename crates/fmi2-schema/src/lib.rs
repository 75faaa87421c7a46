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

/// Declares an enum of `<ScalarVariable>` with the XML keyword of each variant, written once
/// beside it: the enum, `$table` (each keyword and its variant, which the reader parses with),
/// `name()` and `Display` (the keyword).
macro_rules! keyword_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident, keywords $table:ident {
            $($(#[$variant_meta:meta])* $variant:ident = $keyword:literal,)*
        }
    ) => {
        $(#[$meta])*
        pub enum $name {
            $($(#[$variant_meta])* $variant,)*
        }

        #[doc = concat!("The XML keyword of each `", stringify!($name), "`.")]
        pub const $table: &[(&str, $name)] = &[$(($keyword, $name::$variant),)*];

        impl $name {
            /// The keyword of the XML.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $keyword,)*
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

keyword_enum! {
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
    pub enum Causality, keywords CAUSALITIES {
        Parameter = "parameter",
        CalculatedParameter = "calculatedParameter",
        Input = "input",
        Output = "output",
        #[default]
        Local = "local",
        Independent = "independent",
    }
}

keyword_enum! {
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
    pub enum Variability, keywords VARIABILITIES {
        Constant = "constant",
        Fixed = "fixed",
        Tunable = "tunable",
        Discrete = "discrete",
        #[default]
        Continuous = "continuous",
    }
}

keyword_enum! {
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Initial, keywords INITIALS {
        Exact = "exact",
        Approx = "approx",
        Calculated = "calculated",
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
