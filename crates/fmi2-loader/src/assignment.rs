//! `NAME=VALUE`, the one parser of `--set` for every command (`run-fmu`, `verify`, `linearize`).
//!
//! Parsing happens in two steps because the FMU is known only after the command line is read:
//! [`Assignment`]'s `FromStr` splits the text (for clap's `value_parser`), and
//! [`Assignment::resolve`] checks it against a model description: the variable must exist (else
//! the closest name is suggested, `cr` → `Cr`) and the value must parse as its type (Real,
//! Integer, Boolean, String, or an Enumeration's item name or number).

use std::str::FromStr;

use fmi2_schema::{ModelDescription, ScalarVariable, Value, VariableType};
use timeseries_csv::Suggestions;

/// `NAME=VALUE` as given on the command line, before it is checked against an FMU.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Assignment {
    /// The variable's name, trimmed.
    pub name: String,
    /// The value as written, trimmed.
    pub value: String,
}

/// The text is not `NAME=VALUE`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0:?} is not NAME=VALUE")]
pub struct AssignmentSyntaxError(pub String);

/// An [`Assignment`] the FMU cannot take.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SetError {
    /// No variable of that name; `suggestions` are the names the FMU has that are close to it.
    #[error("--set {name}: the FMU has no variable named \"{name}\"{suggestions}")]
    UnknownVariable {
        /// The name given.
        name: String,
        /// The variable names close to it, by case or edit distance.
        suggestions: Suggestions,
    },
    /// The value does not parse as the variable's type.
    #[error("--set {name}={value}: \"{value}\" is not a valid {expected} value for {name}")]
    InvalidValue {
        /// The variable.
        name: String,
        /// The text.
        value: String,
        /// The variable's type.
        expected: VariableType,
    },
}

impl Assignment {
    /// An assignment of `value` (as text) to `name`.
    pub fn new(name: impl Into<String>, value: impl Into<String>) -> Assignment {
        Assignment {
            name: name.into(),
            value: value.into(),
        }
    }

    /// The variable this assignment names in `md`, and its value parsed as the variable's type.
    pub fn resolve<'a>(
        &self,
        md: &'a ModelDescription,
    ) -> Result<(&'a ScalarVariable, Value), SetError> {
        let var = md
            .variable(&self.name)
            .ok_or_else(|| SetError::UnknownVariable {
                name: self.name.clone(),
                suggestions: suggest(md, &self.name),
            })?;
        let value = var
            .parse_value(&self.value, md)
            .ok_or_else(|| SetError::InvalidValue {
                name: self.name.clone(),
                value: self.value.clone(),
                expected: var.variable_type(),
            })?;
        Ok((var, value))
    }
}

/// The variables of `md` whose names are close to `name`, for "did you mean".
pub fn suggest(md: &ModelDescription, name: &str) -> Suggestions {
    Suggestions::for_name(name, md.model_variables.iter().map(|v| v.name.as_str()))
}

impl FromStr for Assignment {
    type Err = AssignmentSyntaxError;

    fn from_str(s: &str) -> Result<Assignment, AssignmentSyntaxError> {
        match s.split_once('=') {
            Some((name, value)) if !name.trim().is_empty() => {
                Ok(Assignment::new(name.trim(), value.trim()))
            }
            _ => Err(AssignmentSyntaxError(s.to_owned())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <ScalarVariable name="Cr" valueReference="0" causality="parameter" variability="fixed"><Real start="0.013"/></ScalarVariable>
    <ScalarVariable name="F_traction" valueReference="1" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="2" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="3" causality="parameter" variability="fixed"><Boolean start="false"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

    fn md() -> ModelDescription {
        ModelDescription::from_xml(XML).unwrap()
    }

    fn resolve(text: &str) -> Result<Value, SetError> {
        let md = md();
        let a: Assignment = text.parse().unwrap();
        a.resolve(&md).map(|(_, v)| v)
    }

    #[test]
    fn splits_on_the_first_equals_sign_and_trims() {
        assert_eq!(
            " label = a=b ".parse::<Assignment>().unwrap(),
            Assignment::new("label", "a=b")
        );
        assert_eq!(
            "Cr0.3".parse::<Assignment>().unwrap_err().to_string(),
            "\"Cr0.3\" is not NAME=VALUE"
        );
        assert!("=1".parse::<Assignment>().is_err());
    }

    #[test]
    fn values_parse_as_the_variables_type() {
        assert_eq!(resolve("Cr=0.31"), Ok(Value::Real(0.31)));
        assert_eq!(resolve("n=3"), Ok(Value::Integer(3)));
        assert_eq!(resolve("on=true"), Ok(Value::Boolean(true)));
        let e = resolve("n=1.5").unwrap_err();
        assert!(matches!(
            e,
            SetError::InvalidValue {
                expected: VariableType::Integer,
                ..
            }
        ));
        assert_eq!(
            resolve("Cr=abc").unwrap_err().to_string(),
            "--set Cr=abc: \"abc\" is not a valid Real value for Cr"
        );
    }

    #[test]
    fn an_unknown_name_gets_did_you_mean() {
        for (typed, meant) in [("cr", "Cr"), ("Crr", "Cr"), ("f_traction", "F_traction")] {
            assert_eq!(
                resolve(&format!("{typed}=1")),
                Err(SetError::UnknownVariable {
                    name: typed.into(),
                    suggestions: Suggestions(vec![meant.into()])
                })
            );
        }
        assert_eq!(
            resolve("cr=1").unwrap_err().to_string(),
            "--set cr: the FMU has no variable named \"cr\"; did you mean \"Cr\"?"
        );
        assert_eq!(
            resolve("gravity=1").unwrap_err().to_string(),
            "--set gravity: the FMU has no variable named \"gravity\""
        );
    }
}
