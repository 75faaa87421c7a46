//! The variable table: what the glue knows about a model.
//!
//! `build.rs` generates one [`ModelInfo`] from `modelDescription/modelDescription.xml`; the glue
//! checks every get/set against it (type, causality, variability, min/max) and stores values in
//! typed arrays indexed by [`VarSpec::slot`].

pub use fmi2_schema::{Causality, Initial, Variability, VariableType};

/// A start value as declared in the XML.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    Real(f64),
    /// Integer and Enumeration.
    Integer(i32),
    Boolean(bool),
    String(&'static str),
}

/// One `ScalarVariable`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarSpec {
    pub name: &'static str,
    pub value_reference: u32,
    pub ty: VariableType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Initial,
    pub start: Option<Start>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub unit: Option<&'static str>,
    /// Index into the storage array of `ty`.
    pub slot: usize,
}

impl VarSpec {
    /// May the importer set this variable? `initialized`: past fmi2ExitInitializationMode.
    /// `Err` says why not.
    pub fn settable(&self, initialized: bool) -> Result<(), &'static str> {
        match (self.causality, self.variability) {
            (Causality::Input, _) => Ok(()),
            (Causality::Parameter, Variability::Tunable) => Ok(()),
            (Causality::Parameter, Variability::Fixed) if !initialized => Ok(()),
            (Causality::Parameter, Variability::Fixed) => Err(
                "it is a fixed parameter and the FMU is initialized (set it before fmi2ExitInitializationMode, or call fmi2Reset)",
            ),
            (Causality::Output, _) => Err("it is an output"),
            (Causality::CalculatedParameter, _) => Err("it is a calculated parameter"),
            (Causality::Local, _) => Err("it is a local variable"),
            (Causality::Independent, _) => Err("it is the independent variable"),
            (_, Variability::Constant) => Err("it is a constant"),
            _ => Err("its causality and variability do not allow it"),
        }
    }
}

/// The whole table plus the identifiers of the model description.
#[derive(Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub guid: &'static str,
    pub log_categories: &'static [&'static str],
    pub variables: &'static [VarSpec],
    /// `real_by_vr[vr]` is the position in `variables` of the Real variable with that value
    /// reference, or `u16::MAX`; likewise for the other types.
    pub real_by_vr: &'static [u16],
    pub integer_by_vr: &'static [u16],
    pub boolean_by_vr: &'static [u16],
    pub string_by_vr: &'static [u16],
    pub n_real: usize,
    pub n_integer: usize,
    pub n_boolean: usize,
    pub n_string: usize,
}

impl ModelInfo {
    /// The variable of type `ty` with value reference `vr`.
    #[inline]
    pub fn lookup(&self, ty: VariableType, vr: u32) -> Option<&'static VarSpec> {
        self.variables.get(self.position(ty, vr)?)
    }

    /// The position in `variables` of the variable of type `ty` with value reference `vr`.
    #[inline]
    pub fn position(&self, ty: VariableType, vr: u32) -> Option<usize> {
        let by_vr = match ty {
            VariableType::Real => self.real_by_vr,
            VariableType::Integer | VariableType::Enumeration => self.integer_by_vr,
            VariableType::Boolean => self.boolean_by_vr,
            VariableType::String => self.string_by_vr,
        };
        let pos = *by_vr.get(vr as usize)?;
        (usize::from(pos) < self.variables.len()).then_some(usize::from(pos))
    }

    /// The variable called `name`.
    pub fn by_name(&self, name: &str) -> Option<&'static VarSpec> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The Real variable stored in `slot` (a slot of [`MeInfo`], say).
    pub fn real_at(&self, slot: usize) -> Option<&'static VarSpec> {
        self.variables
            .iter()
            .find(|v| v.ty == VariableType::Real && v.slot == slot)
    }

    /// Start values of every Real slot (NaN for variables without a start value).
    pub fn real_starts(&self) -> Vec<f64> {
        self.starts(VariableType::Real, f64::NAN, |s| match s {
            Start::Real(x) => Some(x),
            _ => None,
        })
    }

    /// Start values of every Integer slot, Enumerations included (0 where none is declared).
    pub fn integer_starts(&self) -> Vec<i32> {
        self.starts(VariableType::Integer, 0, |s| match s {
            Start::Integer(i) => Some(i),
            _ => None,
        })
    }

    /// Start values of every Boolean slot (false where none is declared).
    pub fn boolean_starts(&self) -> Vec<bool> {
        self.starts(VariableType::Boolean, false, |s| match s {
            Start::Boolean(b) => Some(b),
            _ => None,
        })
    }

    /// Start values of every String slot (empty where none is declared).
    pub fn string_starts(&self) -> Vec<String> {
        self.starts(VariableType::String, String::new(), |s| match s {
            Start::String(t) => Some(t.to_string()),
            _ => None,
        })
    }

    /// Slots of the storage type `ty` (Enumerations in Integer), filled with their start
    /// values where `pick` finds one, else `none`.
    fn starts<T: Clone>(
        &self,
        ty: VariableType,
        none: T,
        pick: impl Fn(Start) -> Option<T>,
    ) -> Vec<T> {
        let n = match ty {
            VariableType::Real => self.n_real,
            VariableType::Integer | VariableType::Enumeration => self.n_integer,
            VariableType::Boolean => self.n_boolean,
            VariableType::String => self.n_string,
        };
        let mut out = vec![none; n];
        for v in self.variables.iter().filter(|v| v.ty.access_type() == ty) {
            if let Some(x) = v.start.and_then(&pick) {
                out[v.slot] = x;
            }
        }
        out
    }
}

/// What the glue knows of a model's Model Exchange interface, generated from the XML with the
/// table: the continuous states, their derivatives and the number of event indicators.
#[derive(Debug)]
pub struct MeInfo {
    /// The Real slots of the continuous states, in the order of ModelStructure/Derivatives (the
    /// order of the state vector of fmi2GetContinuousStates).
    pub states: &'static [usize],
    /// The Real slots of their derivatives, in the same order.
    pub derivatives: &'static [usize],
    /// `numberOfEventIndicators`.
    pub n_event_indicators: usize,
}
