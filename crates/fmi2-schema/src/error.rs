//! What can be wrong in a `modelDescription.xml`.

/// What is wrong in a `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelDescriptionError {
    #[error("not well-formed XML or not an fmiModelDescription: {0}")]
    Xml(String),
    #[error("unsupported fmiVersion \"{0}\": this importer reads FMI 2.0 only")]
    FmiVersion(String),
    #[error("{element} lacks the required attribute {attribute}")]
    Missing { element: String, attribute: String },
    #[error("the required element <{0}> is missing")]
    MissingElement(String),
    #[error("{element}: attribute {attribute}=\"{value}\" is not {expected}")]
    Invalid {
        element: String,
        attribute: String,
        value: String,
        expected: String,
    },
    #[error(
        "{element} must have exactly one type element (Real, Integer, Boolean, String, Enumeration), has {count}"
    )]
    TypeElement { element: String, count: usize },
    #[error("{element}: index {index} is not in 1..={count} (the number of ScalarVariables)")]
    BadIndex {
        element: String,
        index: usize,
        count: usize,
    },
    #[error("two ScalarVariables are named \"{0}\"")]
    DuplicateName(String),
    #[error("neither <CoSimulation> nor <ModelExchange> is present")]
    NoInterface,
    /// An FMI 3.0 construct the FMI 2.0 model has no place for (see
    /// [`ModelDescription::from_fmi3_xml`](crate::ModelDescription::from_fmi3_xml)).
    #[error("{0}")]
    UnsupportedFmi3(String),
}
