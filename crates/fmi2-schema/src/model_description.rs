//! `modelDescription.xml` of FMI 2.0, parsed into typed structs.
//!
//! Parsing is two-stage: quick-xml + serde read the XML into private `Raw*` structs whose
//! attributes are all `Option<String>`, then [`ModelDescription::from_xml`] converts and
//! validates them. Doing the conversion by hand (instead of letting serde parse numbers and
//! enums) lets every error name the element and attribute that is wrong, e.g.
//! `ScalarVariable "h": attribute min="abc" of <Real> is not a number`.
//!
//! Defaults are those of the FMI 2.0 schema (causality `local`, variability `continuous`,
//! capability flags `false`, ...). Unknown elements and attributes (vendor annotations, newer
//! minor-version attributes) are ignored.

use std::collections::HashMap;
use std::fmt;
use std::str::FromStr;

use serde::Deserialize;

use crate::error::ModelDescriptionError;
use crate::{CAUSALITIES, Causality, INITIALS, Initial, VARIABILITIES, Variability, VariableType};

mod fmi3;

/// The parsed `modelDescription.xml`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription {
    /// Always `"2.0"` (checked).
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    pub variable_naming_convention: VariableNamingConvention,
    pub number_of_event_indicators: Option<u32>,
    /// `None` when the FMU does not implement Co-Simulation.
    pub co_simulation: Option<CoSimulation>,
    /// `None` when the FMU does not implement Model Exchange.
    pub model_exchange: Option<ModelExchange>,
    pub unit_definitions: Vec<Unit>,
    pub type_definitions: Vec<SimpleType>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
    /// In document order: ModelStructure indices (1-based) refer to this order.
    pub model_variables: Vec<ScalarVariable>,
    pub model_structure: ModelStructure,
    by_name: HashMap<String, usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum VariableNamingConvention {
    #[default]
    Flat,
    Structured,
}

/// The `<ModelExchange>` element: identifier and capability flags.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ModelExchange {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub completed_integrator_step_not_needed: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

/// The `<CoSimulation>` element: identifier and capability flags.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    /// The standard's spelling is `canRunAsynchronuously`.
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
    /// `<SourceFiles><File name=...>`.
    pub source_files: Vec<String>,
}

/// `<Unit>` of `<UnitDefinitions>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>`: exponents of the SI base units, and `factor`/`offset` to them.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    pub factor: f64,
    pub offset: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

/// `<SimpleType>` of `<TypeDefinitions>`, referenced by a variable's `declaredType`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    pub kind: SimpleTypeKind,
}

#[derive(Clone, Debug, PartialEq)]
pub enum SimpleTypeKind {
    Real {
        quantity: Option<String>,
        unit: Option<String>,
        display_unit: Option<String>,
        relative_quantity: bool,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
        unbounded: bool,
    },
    Integer {
        quantity: Option<String>,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean,
    String,
    Enumeration {
        quantity: Option<String>,
        items: Vec<EnumerationItem>,
    },
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

/// `<Category>` of `<LogCategories>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogCategory {
    pub name: String,
    pub description: Option<String>,
}

/// `<DefaultExperiment>`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// A value of any FMI 2.0 type (Enumeration values are `Integer`).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    /// The access type of this value (never `Enumeration`).
    pub fn variable_type(&self) -> VariableType {
        match self {
            Value::Real(_) => VariableType::Real,
            Value::Integer(_) => VariableType::Integer,
            Value::Boolean(_) => VariableType::Boolean,
            Value::String(_) => VariableType::String,
        }
    }

    /// The value as f64 if it is numeric (Real, Integer, Boolean as 0/1).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Real(v) => Some(v),
            Value::Integer(v) => Some(f64::from(v)),
            Value::Boolean(v) => Some(if v { 1.0 } else { 0.0 }),
            Value::String(_) => None,
        }
    }
}

impl fmt::Display for Value {
    /// Reals in Rust's shortest round-trip form, Booleans as `true`/`false`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v:?}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
            Value::String(v) => f.write_str(v),
        }
    }
}

/// `<ScalarVariable>` with its type element.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    /// As written in the XML; see [`ScalarVariable::effective_initial`] for the default.
    pub initial: Option<Initial>,
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    /// The type element (`<Real>`, `<Integer>`, ...) with its attributes.
    pub kind: VariableKind,
}

/// The type element of a `<ScalarVariable>` and its attributes.
#[derive(Clone, Debug, PartialEq)]
pub enum VariableKind {
    Real(RealAttributes),
    Integer(IntegerAttributes),
    Boolean(BooleanAttributes),
    String(StringAttributes),
    Enumeration(EnumerationAttributes),
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct RealAttributes {
    pub declared_type: Option<String>,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub nominal: Option<f64>,
    pub unbounded: Option<bool>,
    pub start: Option<f64>,
    /// 1-based index of the state this variable is the derivative of.
    pub derivative: Option<u32>,
    pub reinit: bool,
}

#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct IntegerAttributes {
    pub declared_type: Option<String>,
    pub quantity: Option<String>,
    pub min: Option<i32>,
    pub max: Option<i32>,
    pub start: Option<i32>,
}

#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct BooleanAttributes {
    pub declared_type: Option<String>,
    pub start: Option<bool>,
}

#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct StringAttributes {
    pub declared_type: Option<String>,
    pub start: Option<String>,
}

#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct EnumerationAttributes {
    /// Required by the standard for enumerations.
    pub declared_type: String,
    pub quantity: Option<String>,
    pub min: Option<i32>,
    pub max: Option<i32>,
    pub start: Option<i32>,
}

impl ScalarVariable {
    pub fn variable_type(&self) -> VariableType {
        match self.kind {
            VariableKind::Real(_) => VariableType::Real,
            VariableKind::Integer(_) => VariableType::Integer,
            VariableKind::Boolean(_) => VariableType::Boolean,
            VariableKind::String(_) => VariableType::String,
            VariableKind::Enumeration(_) => VariableType::Enumeration,
        }
    }

    /// The `derivative` attribute of a Real (Model Exchange): the 1-based index of the state
    /// this variable is the derivative of.
    pub fn derivative(&self) -> Option<u32> {
        match &self.kind {
            VariableKind::Real(a) => a.derivative,
            _ => None,
        }
    }

    /// The `start` attribute as a [`Value`] (Enumeration as `Integer`).
    pub fn start(&self) -> Option<Value> {
        match &self.kind {
            VariableKind::Real(a) => a.start.map(Value::Real),
            VariableKind::Integer(a) => a.start.map(Value::Integer),
            VariableKind::Boolean(a) => a.start.map(Value::Boolean),
            VariableKind::String(a) => a.start.clone().map(Value::String),
            VariableKind::Enumeration(a) => a.start.map(Value::Integer),
        }
    }

    /// The `min` attribute written on the variable (Real, Integer, Enumeration).
    pub fn min(&self) -> Option<Value> {
        match &self.kind {
            VariableKind::Real(a) => a.min.map(Value::Real),
            VariableKind::Integer(a) => a.min.map(Value::Integer),
            VariableKind::Enumeration(a) => a.min.map(Value::Integer),
            _ => None,
        }
    }

    /// The `max` attribute written on the variable (Real, Integer, Enumeration).
    pub fn max(&self) -> Option<Value> {
        match &self.kind {
            VariableKind::Real(a) => a.max.map(Value::Real),
            VariableKind::Integer(a) => a.max.map(Value::Integer),
            VariableKind::Enumeration(a) => a.max.map(Value::Integer),
            _ => None,
        }
    }

    /// The `unit` attribute written on the variable (Real only). See
    /// [`ModelDescription::unit_of`] for the unit inherited from the declared type.
    pub fn unit(&self) -> Option<&str> {
        match &self.kind {
            VariableKind::Real(a) => a.unit.as_deref(),
            _ => None,
        }
    }

    pub fn declared_type(&self) -> Option<&str> {
        match &self.kind {
            VariableKind::Real(a) => a.declared_type.as_deref(),
            VariableKind::Integer(a) => a.declared_type.as_deref(),
            VariableKind::Boolean(a) => a.declared_type.as_deref(),
            VariableKind::String(a) => a.declared_type.as_deref(),
            VariableKind::Enumeration(a) => Some(&a.declared_type),
        }
    }

    /// `initial` as written, or the default of the standard's causality/variability table
    /// (section 2.2.7); `None` where `initial` is not allowed (inputs, independent).
    pub fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        use Causality as C;
        use Variability as V;
        match (self.causality, self.variability) {
            (C::Input | C::Independent, _) => None,
            (C::Parameter, _) => Some(Initial::Exact),
            (C::CalculatedParameter, _) => Some(Initial::Calculated),
            (C::Output | C::Local, V::Constant) => Some(Initial::Exact),
            (C::Output | C::Local, _) => Some(Initial::Calculated),
        }
    }

    /// Parses `text` as a value of this variable's type: Real as f64, Integer as i32,
    /// Boolean as `true`/`false`/`1`/`0`, String as is, Enumeration as i32 or item name
    /// (item names need `md`, the description this variable belongs to).
    pub fn parse_value(&self, text: &str, md: &ModelDescription) -> Option<Value> {
        let t = text.trim();
        match &self.kind {
            VariableKind::Real(_) => t.parse::<f64>().ok().map(Value::Real),
            VariableKind::Integer(_) => t.parse::<i32>().ok().map(Value::Integer),
            VariableKind::Boolean(_) => parse_bool(t).map(Value::Boolean),
            VariableKind::String(_) => Some(Value::String(text.to_owned())),
            VariableKind::Enumeration(a) => {
                t.parse::<i32>().ok().map(Value::Integer).or_else(|| {
                    let ty = md.type_definition(&a.declared_type)?;
                    match &ty.kind {
                        SimpleTypeKind::Enumeration { items, .. } => items
                            .iter()
                            .find(|i| i.name == t)
                            .map(|i| Value::Integer(i.value)),
                        _ => None,
                    }
                })
            }
        }
    }
}

/// `<ModelStructure>`.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

/// `<Unknown>`: a variable (by 1-based index into ModelVariables) and what it depends on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unknown {
    /// 1-based index into [`ModelDescription::model_variables`] (checked to be in range).
    pub index: usize,
    /// `None`: attribute absent, the unknown may depend on all knowns. `Some(empty)`: on none.
    pub dependencies: Option<Vec<usize>>,
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DependencyKind {
    Dependent,
    Constant,
    Fixed,
    Tunable,
    Discrete,
}

impl ModelDescription {
    /// Parses and validates the text of a `modelDescription.xml`.
    pub fn from_xml(xml: &str) -> Result<ModelDescription, ModelDescriptionError> {
        let raw: RawModelDescription =
            quick_xml::de::from_str(xml).map_err(|e| ModelDescriptionError::Xml(e.to_string()))?;
        raw.convert()
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.by_name.get(name).map(|&i| &self.model_variables[i])
    }

    /// Variables with the given causality, in document order.
    pub fn variables_with_causality(
        &self,
        causality: Causality,
    ) -> impl Iterator<Item = &ScalarVariable> {
        self.model_variables
            .iter()
            .filter(move |v| v.causality == causality)
    }

    /// The value references of the variables with the given causality and type, in document
    /// order.
    pub fn value_references(&self, causality: Causality, ty: VariableType) -> Vec<u32> {
        self.variables_with_causality(causality)
            .filter(|v| v.variable_type() == ty)
            .map(|v| v.value_reference)
            .collect()
    }

    /// The variable an [`Unknown`] refers to.
    pub fn unknown_variable(&self, unknown: &Unknown) -> &ScalarVariable {
        &self.model_variables[unknown.index - 1]
    }

    /// The `<SimpleType>` called `name`.
    pub fn type_definition(&self, name: &str) -> Option<&SimpleType> {
        self.type_definitions.iter().find(|t| t.name == name)
    }

    /// The unit of a Real variable: its own `unit`, else that of its declared type.
    pub fn unit_of<'a>(&'a self, var: &'a ScalarVariable) -> Option<&'a str> {
        if let Some(u) = var.unit() {
            return Some(u);
        }
        let ty = self.type_definition(var.declared_type()?)?;
        match &ty.kind {
            SimpleTypeKind::Real { unit, .. } => unit.as_deref(),
            _ => None,
        }
    }

    /// The model identifier of the Co-Simulation interface, if there is one.
    pub fn co_simulation_identifier(&self) -> Option<&str> {
        self.co_simulation
            .as_ref()
            .map(|c| c.model_identifier.as_str())
    }
}

// ---------------------------------------------------------------------------------------------
// Raw serde structs: attributes as strings, converted below.

/// Declares a raw serde struct whose body may name, as `..group,`, a list of fields that two
/// structs share, each list written once here: `..model_description` (the root's attributes
/// and elements alike in FMI 2.0 and 3.0), `..variable_attrs` (a variable's own attributes),
/// `..type_attrs` (the attributes of a type: on FMI 2.0's type element, on the variable itself
/// in FMI 3.0) and `..type_elements` (FMI 2.0's five type elements, of a `<SimpleType>` and of a
/// `<ScalarVariable>`). Not shared through `#[serde(flatten)]`, with which quick-xml refuses an
/// Enumeration's items (reads_one_type_element_... fails).
macro_rules! raw_struct {
    ($(#[$meta:meta])* struct $name:ident { $($body:tt)* }) => {
        raw_struct!(@munch [$(#[$meta])* struct $name] [] $($body)*);
    };
    (@munch [$($head:tt)*] [$($done:tt)*]) => {
        $($head)* { $($done)* }
    };
    (@munch $head:tt [$($done:tt)*] ..model_description, $($rest:tt)*) => {
        raw_struct!(@munch $head [$($done)*
            #[serde(rename = "@fmiVersion")]
            fmi_version: Option<String>,
            #[serde(rename = "@modelName")]
            model_name: Option<String>,
            #[serde(rename = "@description")]
            description: Option<String>,
            #[serde(rename = "@author")]
            author: Option<String>,
            #[serde(rename = "@version")]
            version: Option<String>,
            #[serde(rename = "@copyright")]
            copyright: Option<String>,
            #[serde(rename = "@license")]
            license: Option<String>,
            #[serde(rename = "@generationTool")]
            generation_tool: Option<String>,
            #[serde(rename = "@generationDateAndTime")]
            generation_date_and_time: Option<String>,
            #[serde(rename = "@variableNamingConvention")]
            variable_naming_convention: Option<String>,
            #[serde(rename = "UnitDefinitions")]
            unit_definitions: Option<RawUnitDefinitions>,
            #[serde(rename = "LogCategories")]
            log_categories: Option<RawLogCategories>,
            #[serde(rename = "DefaultExperiment")]
            default_experiment: Option<RawDefaultExperiment>,
        ] $($rest)*);
    };
    (@munch $head:tt [$($done:tt)*] ..variable_attrs, $($rest:tt)*) => {
        raw_struct!(@munch $head [$($done)*
            #[serde(rename = "@name")]
            name: Option<String>,
            #[serde(rename = "@valueReference")]
            value_reference: Option<String>,
            #[serde(rename = "@description")]
            description: Option<String>,
            #[serde(rename = "@causality")]
            causality: Option<String>,
            #[serde(rename = "@variability")]
            variability: Option<String>,
            #[serde(rename = "@initial")]
            initial: Option<String>,
            #[serde(rename = "@canHandleMultipleSetPerTimeInstant")]
            can_handle_multiple_set_per_time_instant: Option<String>,
        ] $($rest)*);
    };
    (@munch $head:tt [$($done:tt)*] ..type_attrs, $($rest:tt)*) => {
        raw_struct!(@munch $head [$($done)*
            #[serde(rename = "@declaredType")]
            declared_type: Option<String>,
            #[serde(rename = "@quantity")]
            quantity: Option<String>,
            #[serde(rename = "@unit")]
            unit: Option<String>,
            #[serde(rename = "@displayUnit")]
            display_unit: Option<String>,
            #[serde(rename = "@relativeQuantity")]
            relative_quantity: Option<String>,
            #[serde(rename = "@min")]
            min: Option<String>,
            #[serde(rename = "@max")]
            max: Option<String>,
            #[serde(rename = "@nominal")]
            nominal: Option<String>,
            #[serde(rename = "@unbounded")]
            unbounded: Option<String>,
            #[serde(rename = "@start")]
            start: Option<String>,
            #[serde(rename = "@derivative")]
            derivative: Option<String>,
            #[serde(rename = "@reinit")]
            reinit: Option<String>,
        ] $($rest)*);
    };
    (@munch $head:tt [$($done:tt)*] ..type_elements, $($rest:tt)*) => {
        raw_struct!(@munch $head [$($done)*
            #[serde(rename = "Real")]
            real: Option<RawTypeAttrs>,
            #[serde(rename = "Integer")]
            integer: Option<RawTypeAttrs>,
            #[serde(rename = "Boolean")]
            boolean: Option<RawTypeAttrs>,
            #[serde(rename = "String")]
            string: Option<RawTypeAttrs>,
            #[serde(rename = "Enumeration")]
            enumeration: Option<RawTypeAttrs>,
        ] $($rest)*);
    };
    (@munch $head:tt [$($done:tt)*] $(#[$field_meta:meta])* $field:ident: $ty:ty, $($rest:tt)*) => {
        raw_struct!(@munch $head [$($done)* $(#[$field_meta])* $field: $ty,] $($rest)*);
    };
}
use raw_struct;

raw_struct! {
    #[derive(Deserialize)]
    #[serde(rename = "fmiModelDescription")]
    struct RawModelDescription {
        ..model_description,
        #[serde(rename = "@guid")]
        guid: Option<String>,
        #[serde(rename = "@numberOfEventIndicators")]
        number_of_event_indicators: Option<String>,
        #[serde(rename = "ModelExchange")]
        model_exchange: Option<RawInterface>,
        #[serde(rename = "CoSimulation")]
        co_simulation: Option<RawInterface>,
        #[serde(rename = "TypeDefinitions")]
        type_definitions: Option<RawTypeDefinitions>,
        #[serde(rename = "ModelVariables")]
        model_variables: Option<RawModelVariables>,
        #[serde(rename = "ModelStructure")]
        model_structure: Option<RawModelStructure>,
    }
}

/// `<CoSimulation>` and `<ModelExchange>`: one set of attributes, each element reading its own.
#[derive(Deserialize)]
struct RawInterface {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: Option<String>,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: Option<String>,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: Option<String>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: Option<String>,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: Option<String>,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: Option<String>,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: Option<String>,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: Option<String>,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: Option<String>,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: Option<String>,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: Option<String>,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: Option<String>,
    #[serde(rename = "SourceFiles")]
    source_files: Option<RawSourceFiles>,
}

#[derive(Deserialize)]
struct RawSourceFiles {
    #[serde(rename = "File", default)]
    files: Vec<RawNamed>,
}

#[derive(Deserialize)]
struct RawNamed {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
}

#[derive(Deserialize)]
struct RawUnitDefinitions {
    #[serde(rename = "Unit", default)]
    units: Vec<RawUnit>,
}

#[derive(Deserialize)]
struct RawUnit {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "BaseUnit")]
    base_unit: Option<RawBaseUnit>,
    #[serde(rename = "DisplayUnit", default)]
    display_units: Vec<RawDisplayUnit>,
}

#[derive(Deserialize)]
struct RawBaseUnit {
    #[serde(rename = "@kg")]
    kg: Option<String>,
    #[serde(rename = "@m")]
    m: Option<String>,
    #[serde(rename = "@s")]
    s: Option<String>,
    #[serde(rename = "@A")]
    a: Option<String>,
    #[serde(rename = "@K")]
    k: Option<String>,
    #[serde(rename = "@mol")]
    mol: Option<String>,
    #[serde(rename = "@cd")]
    cd: Option<String>,
    #[serde(rename = "@rad")]
    rad: Option<String>,
    #[serde(rename = "@factor")]
    factor: Option<String>,
    #[serde(rename = "@offset")]
    offset: Option<String>,
}

#[derive(Deserialize)]
struct RawDisplayUnit {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@factor")]
    factor: Option<String>,
    #[serde(rename = "@offset")]
    offset: Option<String>,
}

#[derive(Deserialize)]
struct RawTypeDefinitions {
    #[serde(rename = "SimpleType", default)]
    types: Vec<RawSimpleType>,
}

raw_struct! {
    #[derive(Deserialize)]
    struct RawSimpleType {
        #[serde(rename = "@name")]
        name: Option<String>,
        #[serde(rename = "@description")]
        description: Option<String>,
        ..type_elements,
    }
}

raw_struct! {
    /// The attributes of a type element, shared by `<SimpleType>` children and
    /// `<ScalarVariable>` children (each kind reads the ones it has).
    #[derive(Deserialize, Default)]
    struct RawTypeAttrs {
        ..type_attrs,
        #[serde(rename = "Item", default)]
        items: Vec<RawItem>,
    }
}

#[derive(Deserialize)]
struct RawItem {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@value")]
    value: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
}

#[derive(Deserialize)]
struct RawLogCategories {
    #[serde(rename = "Category", default)]
    categories: Vec<RawNamed>,
}

#[derive(Deserialize)]
struct RawDefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: Option<String>,
    #[serde(rename = "@stopTime")]
    stop_time: Option<String>,
    #[serde(rename = "@tolerance")]
    tolerance: Option<String>,
    #[serde(rename = "@stepSize")]
    step_size: Option<String>,
}

#[derive(Deserialize)]
struct RawModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<RawScalarVariable>,
}

raw_struct! {
    #[derive(Deserialize)]
    struct RawScalarVariable {
        ..variable_attrs,
        ..type_elements,
    }
}

#[derive(Deserialize)]
struct RawModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Option<RawUnknownList>,
    #[serde(rename = "Derivatives")]
    derivatives: Option<RawUnknownList>,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Option<RawUnknownList>,
}

#[derive(Deserialize)]
struct RawUnknownList {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<RawUnknown>,
}

#[derive(Deserialize)]
struct RawUnknown {
    #[serde(rename = "@index")]
    index: Option<String>,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
    #[serde(rename = "@dependenciesKind")]
    dependencies_kind: Option<String>,
}

// ---------------------------------------------------------------------------------------------
// Conversion helpers.

fn parse_bool(s: &str) -> Option<bool> {
    match s.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// Where an attribute is, for error messages: e.g. `ScalarVariable "h"`.
struct Ctx<'a>(&'a str);

impl Ctx<'_> {
    fn required(&self, attr: &str, v: Option<String>) -> Result<String, ModelDescriptionError> {
        v.ok_or_else(|| ModelDescriptionError::Missing {
            element: self.0.to_owned(),
            attribute: attr.to_owned(),
        })
    }

    fn parse<T: FromStr>(
        &self,
        attr: &str,
        v: &Option<String>,
        expected: &str,
    ) -> Result<Option<T>, ModelDescriptionError> {
        match v {
            None => Ok(None),
            Some(s) => s
                .trim()
                .parse::<T>()
                .map(Some)
                .map_err(|_| self.invalid(attr, s, expected)),
        }
    }

    /// A required attribute, parsed: absent and unparsable are both errors.
    fn parse_required<T: FromStr>(
        &self,
        attr: &str,
        v: Option<String>,
        expected: &str,
    ) -> Result<T, ModelDescriptionError> {
        let text = Some(self.required(attr, v)?);
        Ok(self.parse(attr, &text, expected)?.expect("present"))
    }

    /// The required `valueReference` attribute of a variable (FMI 2.0 and 3.0) or of an FMI 3.0
    /// `<ModelStructure>` entry.
    fn value_reference(&self, v: Option<String>) -> Result<u32, ModelDescriptionError> {
        self.parse_required("valueReference", v, "an unsigned integer")
    }

    fn boolean(
        &self,
        attr: &str,
        v: &Option<String>,
    ) -> Result<Option<bool>, ModelDescriptionError> {
        match v {
            None => Ok(None),
            Some(s) => parse_bool(s)
                .map(Some)
                .ok_or_else(|| self.invalid(attr, s, "a boolean")),
        }
    }

    fn flag(&self, attr: &str, v: &Option<String>) -> Result<bool, ModelDescriptionError> {
        Ok(self.boolean(attr, v)?.unwrap_or(false))
    }

    fn invalid(&self, attr: &str, value: &str, expected: &str) -> ModelDescriptionError {
        ModelDescriptionError::Invalid {
            element: self.0.to_owned(),
            attribute: attr.to_owned(),
            value: value.to_owned(),
            expected: expected.to_owned(),
        }
    }

    fn keyword<T: Copy>(
        &self,
        attr: &str,
        v: &Option<String>,
        table: &[(&str, T)],
    ) -> Result<Option<T>, ModelDescriptionError> {
        let Some(s) = v else { return Ok(None) };
        match table.iter().find(|(k, _)| *k == s.trim()) {
            Some((_, t)) => Ok(Some(*t)),
            None => {
                let names: Vec<&str> = table.iter().map(|(k, _)| *k).collect();
                Err(self.invalid(attr, s, &format!("one of {}", names.join(", "))))
            }
        }
    }
}

const DEPENDENCY_KINDS: &[(&str, DependencyKind)] = &[
    ("dependent", DependencyKind::Dependent),
    ("constant", DependencyKind::Constant),
    ("fixed", DependencyKind::Fixed),
    ("tunable", DependencyKind::Tunable),
    ("discrete", DependencyKind::Discrete),
];
const NAMING: &[(&str, VariableNamingConvention)] = &[
    ("flat", VariableNamingConvention::Flat),
    ("structured", VariableNamingConvention::Structured),
];

const REAL: &str = "a number";
const INT: &str = "an integer";

impl RawModelDescription {
    fn convert(self) -> Result<ModelDescription, ModelDescriptionError> {
        let root = Ctx("fmiModelDescription");
        let fmi_version = root.required("fmiVersion", self.fmi_version)?;
        if fmi_version.trim() != "2.0" {
            return Err(ModelDescriptionError::FmiVersion(fmi_version));
        }
        let model_name = root.required("modelName", self.model_name)?;
        let guid = root.required("guid", self.guid)?;
        let variable_naming_convention = root
            .keyword(
                "variableNamingConvention",
                &self.variable_naming_convention,
                NAMING,
            )?
            .unwrap_or_default();
        let number_of_event_indicators = root.parse(
            "numberOfEventIndicators",
            &self.number_of_event_indicators,
            INT,
        )?;

        let model_exchange = self
            .model_exchange
            .map(convert_model_exchange)
            .transpose()?;
        let co_simulation = self.co_simulation.map(convert_co_simulation).transpose()?;
        if co_simulation.is_none() && model_exchange.is_none() {
            return Err(ModelDescriptionError::NoInterface);
        }

        let unit_definitions = convert_all(self.unit_definitions.map(|u| u.units), convert_unit)?;
        let type_definitions =
            convert_all(self.type_definitions.map(|t| t.types), convert_simple_type)?;
        let log_categories = convert_log_categories(self.log_categories)?;
        let default_experiment = convert_default_experiment(self.default_experiment)?;

        let raw_vars = self
            .model_variables
            .ok_or_else(|| ModelDescriptionError::MissingElement("ModelVariables".into()))?
            .variables;
        let mut model_variables = Vec::with_capacity(raw_vars.len());
        let mut by_name = HashMap::with_capacity(raw_vars.len());
        for (i, rv) in raw_vars.into_iter().enumerate() {
            let v = convert_variable(rv, i + 1)?;
            if by_name.insert(v.name.clone(), i).is_some() {
                return Err(ModelDescriptionError::DuplicateName(v.name));
            }
            model_variables.push(v);
        }
        let n = model_variables.len();
        for v in &model_variables {
            if let VariableKind::Real(RealAttributes {
                derivative: Some(d),
                ..
            }) = &v.kind
            {
                if *d == 0 || *d as usize > n {
                    return Err(ModelDescriptionError::BadIndex {
                        element: format!("ScalarVariable \"{}\"", v.name),
                        index: *d as usize,
                        count: n,
                    });
                }
            }
        }

        let ms = self
            .model_structure
            .ok_or_else(|| ModelDescriptionError::MissingElement("ModelStructure".into()))?;
        let list = |l: Option<RawUnknownList>,
                    what: &str|
         -> Result<Vec<Unknown>, ModelDescriptionError> {
            convert_all(l.map(|l| l.unknowns), |u| convert_unknown(u, what, n))
        };
        let model_structure = ModelStructure {
            outputs: list(ms.outputs, "Outputs")?,
            derivatives: list(ms.derivatives, "Derivatives")?,
            initial_unknowns: list(ms.initial_unknowns, "InitialUnknowns")?,
        };

        Ok(ModelDescription {
            fmi_version,
            model_name,
            guid,
            description: self.description,
            author: self.author,
            version: self.version,
            copyright: self.copyright,
            license: self.license,
            generation_tool: self.generation_tool,
            generation_date_and_time: self.generation_date_and_time,
            variable_naming_convention,
            number_of_event_indicators,
            co_simulation,
            model_exchange,
            unit_definitions,
            type_definitions,
            log_categories,
            default_experiment,
            model_variables,
            model_structure,
            by_name,
        })
    }
}

fn convert_model_exchange(me: RawInterface) -> Result<ModelExchange, ModelDescriptionError> {
    let c = Ctx("ModelExchange");
    Ok(ModelExchange {
        model_identifier: c.required("modelIdentifier", me.model_identifier)?,
        needs_execution_tool: c.flag("needsExecutionTool", &me.needs_execution_tool)?,
        completed_integrator_step_not_needed: c.flag(
            "completedIntegratorStepNotNeeded",
            &me.completed_integrator_step_not_needed,
        )?,
        can_be_instantiated_only_once_per_process: c.flag(
            "canBeInstantiatedOnlyOncePerProcess",
            &me.can_be_instantiated_only_once_per_process,
        )?,
        can_not_use_memory_management_functions: c.flag(
            "canNotUseMemoryManagementFunctions",
            &me.can_not_use_memory_management_functions,
        )?,
        can_get_and_set_fmu_state: c.flag("canGetAndSetFMUstate", &me.can_get_and_set_fmu_state)?,
        can_serialize_fmu_state: c.flag("canSerializeFMUstate", &me.can_serialize_fmu_state)?,
        provides_directional_derivative: c.flag(
            "providesDirectionalDerivative",
            &me.provides_directional_derivative,
        )?,
    })
}

fn convert_co_simulation(cs: RawInterface) -> Result<CoSimulation, ModelDescriptionError> {
    let c = Ctx("CoSimulation");
    let model_identifier = c.required("modelIdentifier", cs.model_identifier)?;
    // The identifier names the binary: refuse anything that could leave the binaries folder.
    if model_identifier.is_empty()
        || model_identifier.contains(['/', '\\', '\0'])
        || model_identifier.starts_with('.')
    {
        return Err(c.invalid("modelIdentifier", &model_identifier, "a plain file name"));
    }
    Ok(CoSimulation {
        model_identifier,
        needs_execution_tool: c.flag("needsExecutionTool", &cs.needs_execution_tool)?,
        can_handle_variable_communication_step_size: c.flag(
            "canHandleVariableCommunicationStepSize",
            &cs.can_handle_variable_communication_step_size,
        )?,
        can_interpolate_inputs: c.flag("canInterpolateInputs", &cs.can_interpolate_inputs)?,
        max_output_derivative_order: c
            .parse(
                "maxOutputDerivativeOrder",
                &cs.max_output_derivative_order,
                INT,
            )?
            .unwrap_or(0),
        can_run_asynchronuously: c.flag("canRunAsynchronuously", &cs.can_run_asynchronuously)?,
        can_be_instantiated_only_once_per_process: c.flag(
            "canBeInstantiatedOnlyOncePerProcess",
            &cs.can_be_instantiated_only_once_per_process,
        )?,
        can_not_use_memory_management_functions: c.flag(
            "canNotUseMemoryManagementFunctions",
            &cs.can_not_use_memory_management_functions,
        )?,
        can_get_and_set_fmu_state: c.flag("canGetAndSetFMUstate", &cs.can_get_and_set_fmu_state)?,
        can_serialize_fmu_state: c.flag("canSerializeFMUstate", &cs.can_serialize_fmu_state)?,
        provides_directional_derivative: c.flag(
            "providesDirectionalDerivative",
            &cs.provides_directional_derivative,
        )?,
        source_files: convert_all(cs.source_files.map(|s| s.files), |f| {
            Ctx("File").required("name", f.name)
        })?,
    })
}

/// `<LogCategories>` (absent: none).
fn convert_log_categories(
    c: Option<RawLogCategories>,
) -> Result<Vec<LogCategory>, ModelDescriptionError> {
    convert_all(c.map(|c| c.categories), |c| {
        Ok(LogCategory {
            name: Ctx("Category").required("name", c.name)?,
            description: c.description,
        })
    })
}

/// `<DefaultExperiment>`, the same element in FMI 2.0 and 3.0.
fn convert_default_experiment(
    d: Option<RawDefaultExperiment>,
) -> Result<Option<DefaultExperiment>, ModelDescriptionError> {
    let Some(d) = d else { return Ok(None) };
    let c = Ctx("DefaultExperiment");
    Ok(Some(DefaultExperiment {
        start_time: c.parse("startTime", &d.start_time, REAL)?,
        stop_time: c.parse("stopTime", &d.stop_time, REAL)?,
        tolerance: c.parse("tolerance", &d.tolerance, REAL)?,
        step_size: c.parse("stepSize", &d.step_size, REAL)?,
    }))
}

/// Each element of an optional list element (`<UnitDefinitions>`, ...; absent = empty) converted
/// by `convert`; the first refusal is the error.
fn convert_all<R, T>(
    list: Option<Vec<R>>,
    convert: impl FnMut(R) -> Result<T, ModelDescriptionError>,
) -> Result<Vec<T>, ModelDescriptionError> {
    list.unwrap_or_default().into_iter().map(convert).collect()
}

fn convert_unit(u: RawUnit) -> Result<Unit, ModelDescriptionError> {
    let name = Ctx("Unit").required("name", u.name)?;
    let ctx_name = format!("Unit \"{name}\"");
    let c = Ctx(&ctx_name);
    let base_unit = match u.base_unit {
        None => None,
        Some(b) => {
            let e = |attr: &str, v: &Option<String>| -> Result<i32, ModelDescriptionError> {
                Ok(c.parse(attr, v, INT)?.unwrap_or(0))
            };
            Some(BaseUnit {
                kg: e("kg", &b.kg)?,
                m: e("m", &b.m)?,
                s: e("s", &b.s)?,
                a: e("A", &b.a)?,
                k: e("K", &b.k)?,
                mol: e("mol", &b.mol)?,
                cd: e("cd", &b.cd)?,
                rad: e("rad", &b.rad)?,
                factor: c.parse("factor", &b.factor, REAL)?.unwrap_or(1.0),
                offset: c.parse("offset", &b.offset, REAL)?.unwrap_or(0.0),
            })
        }
    };
    let display_units = u
        .display_units
        .into_iter()
        .map(|d| {
            Ok(DisplayUnit {
                name: c.required("DisplayUnit name", d.name)?,
                factor: c.parse("factor", &d.factor, REAL)?.unwrap_or(1.0),
                offset: c.parse("offset", &d.offset, REAL)?.unwrap_or(0.0),
            })
        })
        .collect::<Result<_, ModelDescriptionError>>()?;
    Ok(Unit {
        name,
        base_unit,
        display_units,
    })
}

/// Exactly one of the five type elements must be present.
fn one_type_element(
    element: &str,
    real: Option<RawTypeAttrs>,
    integer: Option<RawTypeAttrs>,
    boolean: Option<RawTypeAttrs>,
    string: Option<RawTypeAttrs>,
    enumeration: Option<RawTypeAttrs>,
) -> Result<(VariableType, RawTypeAttrs), ModelDescriptionError> {
    let mut found = Vec::new();
    for (t, a) in [
        (VariableType::Real, real),
        (VariableType::Integer, integer),
        (VariableType::Boolean, boolean),
        (VariableType::String, string),
        (VariableType::Enumeration, enumeration),
    ] {
        if let Some(a) = a {
            found.push((t, a));
        }
    }
    if found.len() != 1 {
        return Err(ModelDescriptionError::TypeElement {
            element: element.to_owned(),
            count: found.len(),
        });
    }
    Ok(found.pop().expect("one element"))
}

fn convert_simple_type(t: RawSimpleType) -> Result<SimpleType, ModelDescriptionError> {
    let name = Ctx("SimpleType").required("name", t.name)?;
    let ctx_name = format!("SimpleType \"{name}\"");
    let c = Ctx(&ctx_name);
    let (ty, a) = one_type_element(
        &ctx_name,
        t.real,
        t.integer,
        t.boolean,
        t.string,
        t.enumeration,
    )?;
    let kind = match ty {
        VariableType::Real => SimpleTypeKind::Real {
            quantity: a.quantity,
            unit: a.unit,
            display_unit: a.display_unit,
            relative_quantity: c.flag("relativeQuantity", &a.relative_quantity)?,
            min: c.parse("min", &a.min, REAL)?,
            max: c.parse("max", &a.max, REAL)?,
            nominal: c.parse("nominal", &a.nominal, REAL)?,
            unbounded: c.flag("unbounded", &a.unbounded)?,
        },
        VariableType::Integer => SimpleTypeKind::Integer {
            quantity: a.quantity,
            min: c.parse("min", &a.min, INT)?,
            max: c.parse("max", &a.max, INT)?,
        },
        VariableType::Boolean => SimpleTypeKind::Boolean,
        VariableType::String => SimpleTypeKind::String,
        VariableType::Enumeration => SimpleTypeKind::Enumeration {
            quantity: a.quantity,
            items: a
                .items
                .into_iter()
                .map(|i| {
                    let v = c.required("Item value", i.value)?;
                    Ok(EnumerationItem {
                        name: c.required("Item name", i.name)?,
                        value: c
                            .parse("Item value", &Some(v), INT)?
                            .expect("value is present"),
                        description: i.description,
                    })
                })
                .collect::<Result<_, ModelDescriptionError>>()?,
        },
    };
    Ok(SimpleType {
        name,
        description: t.description,
        kind,
    })
}

fn convert_variable(
    v: RawScalarVariable,
    index: usize,
) -> Result<ScalarVariable, ModelDescriptionError> {
    let name = Ctx(&format!("ScalarVariable #{index}")).required("name", v.name)?;
    let ctx_name = format!("ScalarVariable \"{name}\"");
    let c = Ctx(&ctx_name);
    let value_reference = c.value_reference(v.value_reference)?;
    let causality = c
        .keyword("causality", &v.causality, CAUSALITIES)?
        .unwrap_or_default();
    let variability = c
        .keyword("variability", &v.variability, VARIABILITIES)?
        .unwrap_or_default();
    let initial = c.keyword("initial", &v.initial, INITIALS)?;
    let can_handle_multiple_set_per_time_instant = c.boolean(
        "canHandleMultipleSetPerTimeInstant",
        &v.can_handle_multiple_set_per_time_instant,
    )?;
    let (ty, a) = one_type_element(
        &ctx_name,
        v.real,
        v.integer,
        v.boolean,
        v.string,
        v.enumeration,
    )?;
    let kind = convert_kind(ty, a, &c)?;
    Ok(ScalarVariable {
        name,
        value_reference,
        description: v.description,
        causality,
        variability,
        initial,
        can_handle_multiple_set_per_time_instant,
        kind,
    })
}

/// The type element's attributes as the variable's kind, for a variable of type `ty`; `c`
/// names the variable in errors.
fn convert_kind(
    ty: VariableType,
    a: RawTypeAttrs,
    c: &Ctx<'_>,
) -> Result<VariableKind, ModelDescriptionError> {
    Ok(match ty {
        VariableType::Real => VariableKind::Real(RealAttributes {
            declared_type: a.declared_type,
            quantity: a.quantity,
            unit: a.unit,
            display_unit: a.display_unit,
            relative_quantity: c.boolean("relativeQuantity", &a.relative_quantity)?,
            min: c.parse("min", &a.min, REAL)?,
            max: c.parse("max", &a.max, REAL)?,
            nominal: c.parse("nominal", &a.nominal, REAL)?,
            unbounded: c.boolean("unbounded", &a.unbounded)?,
            start: c.parse("start", &a.start, REAL)?,
            derivative: c.parse("derivative", &a.derivative, INT)?,
            reinit: c.flag("reinit", &a.reinit)?,
        }),
        VariableType::Integer => VariableKind::Integer(IntegerAttributes {
            declared_type: a.declared_type,
            quantity: a.quantity,
            min: c.parse("min", &a.min, INT)?,
            max: c.parse("max", &a.max, INT)?,
            start: c.parse("start", &a.start, INT)?,
        }),
        VariableType::Boolean => VariableKind::Boolean(BooleanAttributes {
            declared_type: a.declared_type,
            start: c.boolean("start", &a.start)?,
        }),
        VariableType::String => VariableKind::String(StringAttributes {
            declared_type: a.declared_type,
            start: a.start,
        }),
        VariableType::Enumeration => VariableKind::Enumeration(EnumerationAttributes {
            declared_type: c.required("declaredType", a.declared_type)?,
            quantity: a.quantity,
            min: c.parse("min", &a.min, INT)?,
            max: c.parse("max", &a.max, INT)?,
            start: c.parse("start", &a.start, INT)?,
        }),
    })
}

fn convert_unknown(u: RawUnknown, list: &str, n: usize) -> Result<Unknown, ModelDescriptionError> {
    let ctx_name = format!("ModelStructure/{list}/Unknown");
    let c = Ctx(&ctx_name);
    let check = |i: usize| -> Result<usize, ModelDescriptionError> {
        if i == 0 || i > n {
            Err(ModelDescriptionError::BadIndex {
                element: ctx_name.clone(),
                index: i,
                count: n,
            })
        } else {
            Ok(i)
        }
    };
    let index = check(c.parse_required("index", u.index, INT)?)?;
    let dependencies = match &u.dependencies {
        None => None,
        Some(s) => Some(
            s.split_whitespace()
                .map(|t| {
                    let i = t
                        .parse::<usize>()
                        .map_err(|_| c.invalid("dependencies", s, "indices"))?;
                    check(i)
                })
                .collect::<Result<Vec<_>, _>>()?,
        ),
    };
    let dependencies_kind = match &u.dependencies_kind {
        None => None,
        Some(s) => Some(
            s.split_whitespace()
                .map(|t| {
                    c.keyword("dependenciesKind", &Some(t.to_owned()), DEPENDENCY_KINDS)
                        .map(|k| k.expect("present"))
                })
                .collect::<Result<Vec<_>, _>>()?,
        ),
    };
    if let (Some(d), Some(k)) = (&dependencies, &dependencies_kind) {
        if d.len() != k.len() {
            return Err(c.invalid(
                "dependenciesKind",
                u.dependencies_kind.as_deref().unwrap_or(""),
                &format!("{} entries, one per dependency", d.len()),
            ));
        }
    }
    Ok(Unknown {
        index,
        dependencies,
        dependencies_kind,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}">
  <CoSimulation modelIdentifier="M" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="e" valueReference="1" causality="parameter" variability="fixed">
      <Enumeration declaredType="E" start="2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_minimal() {
        let md = ModelDescription::from_xml(MINIMAL).unwrap();
        assert_eq!(md.co_simulation_identifier(), Some("M"));
        assert!(
            md.co_simulation
                .as_ref()
                .unwrap()
                .can_handle_variable_communication_step_size
        );
        let x = md.variable("x").unwrap();
        assert_eq!(x.causality, Causality::Output);
        assert_eq!(x.variability, Variability::Continuous);
        assert_eq!(x.effective_initial(), Some(Initial::Calculated));
        assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![]));
        assert_eq!(md.variable("e").unwrap().start(), Some(Value::Integer(2)));
    }

    #[test]
    fn rejects_wrong_version_and_bad_attributes() {
        let e = ModelDescription::from_xml(
            &MINIMAL.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\""),
        )
        .unwrap_err();
        assert!(matches!(e, ModelDescriptionError::FmiVersion(v) if v == "3.0"));
        let e = ModelDescription::from_xml(
            &MINIMAL.replace("causality=\"output\"", "causality=\"out\""),
        )
        .unwrap_err();
        assert!(e.to_string().contains("ScalarVariable \"x\""), "{e}");
        let e =
            ModelDescription::from_xml(&MINIMAL.replace("index=\"1\"", "index=\"7\"")).unwrap_err();
        assert!(
            matches!(e, ModelDescriptionError::BadIndex { index: 7, .. }),
            "{e}"
        );
        let e =
            ModelDescription::from_xml(&MINIMAL.replace("name=\"e\"", "name=\"x\"")).unwrap_err();
        assert!(matches!(e, ModelDescriptionError::DuplicateName(_)), "{e}");
    }

    /// The type element of a `<SimpleType>` and of a `<ScalarVariable>`: exactly one, with its
    /// attributes and an enumeration's items.
    #[test]
    fn reads_one_type_element_with_its_attributes_and_items() {
        let typed = MINIMAL.replace(
            "  <ModelVariables>",
            r#"  <TypeDefinitions>
    <SimpleType name="E"><Enumeration><Item name="a" value="1"/><Item name="b" value="2"/></Enumeration></SimpleType>
    <SimpleType name="F"><Real unit="N" min="-1" max="2.5"/></SimpleType>
  </TypeDefinitions>
  <ModelVariables>"#,
        );
        let md = ModelDescription::from_xml(&typed).unwrap();
        let names = |t: &SimpleType| match &t.kind {
            SimpleTypeKind::Enumeration { items, .. } => {
                items.iter().map(|i| (i.name.clone(), i.value)).collect()
            }
            _ => Vec::new(),
        };
        assert_eq!(
            names(&md.type_definitions[0]),
            vec![("a".to_string(), 1), ("b".to_string(), 2)]
        );
        assert!(matches!(
            &md.type_definitions[1].kind,
            SimpleTypeKind::Real { unit: Some(u), min: Some(lo), max: Some(hi), .. }
                if u == "N" && *lo == -1.0 && *hi == 2.5
        ));
        let two = MINIMAL.replace(
            "><Real/></ScalarVariable>",
            "><Real/><Integer/></ScalarVariable>",
        );
        let e = ModelDescription::from_xml(&two).unwrap_err();
        assert!(
            matches!(&e, ModelDescriptionError::TypeElement { count: 2, .. }),
            "{e}"
        );
    }
}
