//! Why the FMI 3 layer refused a call, by kind (the FMI 2 glue's own refusals are
//! [`fmi2_export::Error`], kept by the FMI 2 instance underneath). `Display` is written by hand,
//! as the FMI 2 glue's.

use crate::glue::State;
use std::fmt;

#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// The function may not be called in the instance's state (FMI 3.0, section 4.3.1).
    NotAllowedInState { state: State },
    /// A function of a mode or capability this FMU does not provide; why.
    Unsupported(&'static str),
    /// `eventModeUsed = true`, but the FMU declares `hasEventMode = false`.
    EventModeRequested,
    /// An interface type the FMU's FMI 3 archive does not declare.
    InterfaceNotProvided(&'static str),
    /// The number of values is not the number of value references (all variables are scalars).
    ValueCount { n_refs: usize, n_values: usize },
    /// `values[k]` of fmi3SetInt64 does not fit the model's 32-bit Integers.
    Int64OutOfRange { k: usize, value: i64 },
    /// A Model Exchange function on a Co-Simulation instance.
    NotModelExchange,
    /// A required pointer argument is NULL.
    NullArgument(&'static str),
    /// fmi3SetFloat64 of the independent variable.
    TimeNotSettable,
    /// A get or set of a type the model has no variable of (`vr`: the first reference).
    NoVariableOfType {
        type_name: &'static str,
        vr: Option<u32>,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NotAllowedInState { state } => {
                write!(f, "not allowed in state {}", state.name())
            }
            Error::Unsupported(why) => f.write_str(why),
            Error::EventModeRequested => f.write_str(
                "eventModeUsed = true, but this FMU has no Event Mode (hasEventMode = false)",
            ),
            Error::InterfaceNotProvided(what) => write!(
                f,
                "this FMU does not provide {what}; its FMI 3.0 archive declares Co-Simulation and \
                 Model Exchange"
            ),
            Error::NotModelExchange => f.write_str(
                "a Model Exchange function, but the instance was instantiated for Co-Simulation",
            ),
            Error::NullArgument(what) => write!(f, "{what} is NULL"),
            Error::ValueCount { n_refs, n_values } => write!(
                f,
                "{n_values} values for {n_refs} value references: every variable of this FMU is \
                 a scalar, so the numbers must be equal"
            ),
            Error::Int64OutOfRange { k, value } => write!(
                f,
                "values[{k}] = {value} does not fit the 32-bit range of the model's integers"
            ),
            Error::TimeNotSettable => f.write_str(
                "the independent variable time is not settable: the time is the start time of \
                 fmi3EnterInitializationMode and advances with fmi3DoStep (Co-Simulation) or fmi3SetTime \
                 (Model Exchange)",
            ),
            Error::NoVariableOfType { type_name, vr } => match vr {
                Some(vr) => write!(
                    f,
                    "this FMU has no {type_name} variable (value reference {vr})"
                ),
                None => write!(f, "this FMU has no {type_name} variable"),
            },
        }
    }
}

impl std::error::Error for Error {}
