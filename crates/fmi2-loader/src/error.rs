//! The loader's error types.
//!
//! - [`LoadError`]: opening an FMU (archive, model description, shared library, symbols).
//! - [`ModelDescriptionError`] (from `fmi2-schema`): what is wrong in `modelDescription.xml`.
//! - [`FmiError`]: an FMI function returned a status worse than `fmi2Warning`, with the log
//!   lines the FMU emitted during that call.
//! - [`Error`]: everything an [`Instance`](super::Instance) method can fail with.

use std::fmt;
use std::path::PathBuf;

use fmi2_schema::{ModelDescriptionError, VariableType};
use fmi2_sys::fmi2Status;

use crate::logger::LogMessage;

/// Opening an FMU failed.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not a valid FMU (zip) archive: {source}")]
    Zip {
        path: PathBuf,
        source: zip::result::ZipError,
    },
    /// The FMU (archive or directory, as given) has no `modelDescription.xml` at its top level.
    #[error("{0} is not an FMU: it has no modelDescription.xml at its top level")]
    MissingModelDescription(PathBuf),
    #[error("modelDescription.xml is not valid UTF-8")]
    NotUtf8,
    #[error("invalid modelDescription.xml: {0}")]
    ModelDescription(#[from] ModelDescriptionError),
    /// No `<CoSimulation>`: at load when there is no `<ModelExchange>` either, and for a
    /// Co-Simulation instance of a Model Exchange-only FMU.
    #[error("the FMU does not implement FMI 2.0 Co-Simulation (no <CoSimulation> element)")]
    NotCoSimulation,
    #[error("this importer has no FMI 2.0 platform folder for {os}/{arch}")]
    UnsupportedPlatform {
        os: &'static str,
        arch: &'static str,
    },
    #[error(
        "the FMU has no binary for this platform: {} is missing (binaries it has: {})",
        .expected.display(),
        if .found.is_empty() { "none".to_owned() } else { .found.join(", ") }
    )]
    MissingBinary {
        /// The library this platform needs, relative to the FMU's root.
        expected: PathBuf,
        /// The platform folders under `binaries/`.
        found: Vec<String>,
    },
    /// An FMI 3.0 FMU without `<CoSimulation>` (this loader runs FMI 3.0 Co-Simulation only).
    #[error(
        "the FMU does not implement FMI 3.0 Co-Simulation (no <CoSimulation> element); this \
         importer runs FMI 3.0 Co-Simulation only"
    )]
    NotFmi3CoSimulation,
    /// `fmiVersion` neither 2.0 nor 3.x.
    #[error("unsupported fmiVersion \"{0}\": this importer reads FMI 2.0 and FMI 3.0")]
    FmiVersion(String),
    #[error("this importer has no FMI 3.0 platform tuple for {os}/{arch}")]
    UnsupportedFmi3Platform {
        os: &'static str,
        arch: &'static str,
    },
    /// Functions every FMI 3.0 Co-Simulation FMU must export.
    #[error(
        "the shared library {path} lacks the FMI 3.0 function(s) {} (which every Co-Simulation \
         FMU must export)",
        .symbols.join(", ")
    )]
    MissingFmi3Symbols {
        path: PathBuf,
        symbols: Vec<&'static str>,
    },
    #[error("cannot load the shared library {path}: {source}")]
    Library {
        path: PathBuf,
        source: libloading::Error,
    },
    /// Functions that every FMU must export, or that a capability flag of the model description
    /// promises ([`Fmi2Functions::requirement`](crate::Fmi2Functions::requirement)).
    #[error(
        "the shared library {path} lacks the FMI 2.0 function(s) {}",
        required_by(.symbols, .flags)
    )]
    MissingSymbols {
        path: PathBuf,
        symbols: Vec<&'static str>,
        /// Per symbol: the capability flag that requires it, `None` if every FMU must export it.
        flags: Vec<Option<&'static str>>,
    },
}

/// Each missing function with what requires it.
fn required_by(symbols: &[&'static str], flags: &[Option<&'static str>]) -> String {
    symbols
        .iter()
        .zip(flags)
        .map(|(s, flag)| match flag {
            Some(element) if element.starts_with('<') => {
                format!("{s} (which {element} in modelDescription.xml requires)")
            }
            Some(flag) => format!("{s} (which {flag}=\"true\" in modelDescription.xml requires)"),
            None => format!("{s} (which every Co-Simulation FMU must export)"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// An FMI function returned `fmi2Discard`, `fmi2Error`, `fmi2Fatal` or (where not expected)
/// `fmi2Pending`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct FmiError {
    /// The C name, e.g. `"fmi2DoStep"`.
    pub function: &'static str,
    pub status: fmi2Status,
    /// What the FMU logged during the failing call.
    pub log: Vec<LogMessage>,
}

impl fmt::Display for FmiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let fmi3 = self.function.starts_with("fmi3");
        write!(
            f,
            "{} returned {}",
            self.function,
            crate::logger::status_name(self.status, fmi3)
        )?;
        write_log(f, &self.log)
    }
}

fn write_log(f: &mut fmt::Formatter<'_>, log: &[LogMessage]) -> fmt::Result {
    for m in log {
        write!(f, "\n  {m}")?;
    }
    Ok(())
}

struct LogLines<'a>(&'a [LogMessage]);

impl fmt::Display for LogLines<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_log(f, self.0)
    }
}

/// What an instantiation that returned NULL logged or, when nothing, the common cause: the
/// model description's `token` (`"a guid"`, ...) differs from the binary's.
fn instantiate_log(log: &[LogMessage], token: &str) -> String {
    if log.is_empty() {
        format!(
            " and logged nothing ({token} in modelDescription.xml that differs from the binary's \
             is a common cause)"
        )
    } else {
        LogLines(log).to_string()
    }
}

/// Everything an instance operation can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Load(#[from] LoadError),
    #[error(transparent)]
    Fmi(#[from] FmiError),
    #[error(
        "fmi2Instantiate returned NULL for instance \"{instance_name}\"{}",
        instantiate_log(.log, "a guid")
    )]
    InstantiateFailed {
        instance_name: String,
        log: Vec<LogMessage>,
    },
    /// `fmi3InstantiateCoSimulation` returned NULL.
    #[error(
        "fmi3InstantiateCoSimulation returned NULL for instance \"{instance_name}\"{}",
        instantiate_log(.log, "an instantiationToken")
    )]
    Instantiate3Failed {
        instance_name: String,
        log: Vec<LogMessage>,
    },
    #[error("the FMU can be instantiated only once per process and already has a live instance")]
    AlreadyInstantiated,
    #[error("an earlier call returned fmi2Fatal: no further calls into this FMU are allowed")]
    FatalEarlier,
    #[error("no variable named \"{0}\"")]
    UnknownVariable(String),
    #[error("variable \"{name}\" is of type {actual}, not {expected}")]
    TypeMismatch {
        name: String,
        expected: VariableType,
        actual: VariableType,
    },
    #[error("{function}: {values} values for {references} value references")]
    LengthMismatch {
        function: &'static str,
        references: usize,
        values: usize,
    },
    #[error("the string {0:?} contains a NUL byte and cannot be passed to C")]
    Nul(String),
    #[error("{function} reported success but returned a NULL {what}")]
    NullFromFmu {
        function: &'static str,
        what: &'static str,
    },
    /// A Model Exchange instance of an FMU whose model description has no `<ModelExchange>`, or
    /// whose Model Exchange binary is not the Co-Simulation one (another model identifier).
    #[error("{0}")]
    NoModelExchange(&'static str),
    /// A Model Exchange function called on a Co-Simulation instance.
    #[error("{function} is a Model Exchange function; this is a Co-Simulation instance")]
    NotModelExchange { function: &'static str },
    #[error("the FMU state belongs to another instance")]
    ForeignState,
    /// An optional function that the FMU's library does not export (allowed when no capability
    /// flag of its model description promises it).
    #[error(
        "{function} is not provided by this FMU (its library does not export it, and no \
         capability flag in its model description promises it)"
    )]
    NotProvided { function: &'static str },
}

impl Error {
    /// The FMU's log lines attached to this error, if any.
    pub fn log(&self) -> &[LogMessage] {
        match self {
            Error::Fmi(e) => &e.log,
            Error::InstantiateFailed { log, .. } | Error::Instantiate3Failed { log, .. } => log,
            _ => &[],
        }
    }
}
