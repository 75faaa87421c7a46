//! `modelDescription.xml` of FMI 3.0, read into the FMI 2.0 model: see
//! [`ModelDescription::from_fmi3_xml`].

use std::collections::HashMap;

use serde::Deserialize;

use super::*;

raw_struct! {
    #[derive(Deserialize)]
    #[serde(rename = "fmiModelDescription")]
    struct Raw3ModelDescription {
        ..model_description,
        #[serde(rename = "@instantiationToken")]
        instantiation_token: Option<String>,
        #[serde(rename = "ModelExchange")]
        model_exchange: Option<Raw3Interface>,
        #[serde(rename = "CoSimulation")]
        co_simulation: Option<Raw3Interface>,
        #[serde(rename = "ModelVariables")]
        model_variables: Option<Raw3ModelVariables>,
        #[serde(rename = "ModelStructure")]
        model_structure: Option<Raw3ModelStructure>,
    }
}

/// `<CoSimulation>` and `<ModelExchange>` of FMI 3.0 (the capability flags are spelt
/// differently from FMI 2.0's).
#[derive(Deserialize)]
struct Raw3Interface {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: Option<String>,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: Option<String>,
    #[serde(rename = "@needsCompletedIntegratorStep")]
    needs_completed_integrator_step: Option<String>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: Option<String>,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: Option<String>,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: Option<String>,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_fmu_state: Option<String>,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_fmu_state: Option<String>,
    #[serde(rename = "@providesDirectionalDerivatives")]
    provides_directional_derivatives: Option<String>,
}

#[derive(Deserialize)]
struct Raw3ModelVariables {
    #[serde(rename = "$value", default)]
    variables: Vec<Raw3Variable>,
}

/// A child of `<ModelVariables>`: the element name is the type.
#[derive(Deserialize)]
enum Raw3Variable {
    Float32(Raw3Attrs),
    Float64(Raw3Attrs),
    Int8(Raw3Attrs),
    UInt8(Raw3Attrs),
    Int16(Raw3Attrs),
    UInt16(Raw3Attrs),
    Int32(Raw3Attrs),
    UInt32(Raw3Attrs),
    Int64(Raw3Attrs),
    UInt64(Raw3Attrs),
    Boolean(Raw3Attrs),
    String(Raw3Attrs),
    Binary(Raw3Attrs),
    Enumeration(Raw3Attrs),
    Clock(Raw3Attrs),
}

raw_struct! {
    /// An FMI 3.0 variable: its own attributes and those of its type, on one element.
    #[derive(Deserialize, Default)]
    struct Raw3Attrs {
        ..variable_attrs,
        ..type_attrs,
        /// `<Start value="..."/>` of a String variable.
        #[serde(rename = "Start", default)]
        start_elements: Vec<Raw3Start>,
        #[serde(rename = "Dimension", default)]
        dimensions: Vec<serde::de::IgnoredAny>,
    }
}

#[derive(Deserialize)]
struct Raw3Start {
    #[serde(rename = "@value")]
    value: Option<String>,
}

#[derive(Deserialize)]
struct Raw3ModelStructure {
    #[serde(rename = "Output", default)]
    outputs: Vec<Raw3Unknown>,
    #[serde(rename = "ContinuousStateDerivative", default)]
    derivatives: Vec<Raw3Unknown>,
    #[serde(rename = "InitialUnknown", default)]
    initial_unknowns: Vec<Raw3Unknown>,
    #[serde(rename = "EventIndicator", default)]
    event_indicators: Vec<Raw3Unknown>,
}

#[derive(Deserialize)]
struct Raw3Unknown {
    #[serde(rename = "@valueReference")]
    value_reference: Option<String>,
}

impl ModelDescription {
    /// Parses and validates an FMI 3.0 `modelDescription.xml` into the same typed
    /// [`ModelDescription`] as FMI 2.0, so that an importer's layers above the XML (start
    /// values, input tables, recording) serve both.
    ///
    /// Only what maps one to one is read: scalar `Float64` (as Real), `Int32` (as Integer),
    /// `Boolean` and `String` variables. Any other type (`Float32`, the other integer widths,
    /// `Enumeration`, which FMI 3.0 accesses as `Int64`, `Binary`, `Clock`) and any array
    /// variable (`<Dimension>`) is refused with its name: the FMI 2.0 model has no place for it.
    /// The differences the conversion makes explicit:
    ///
    /// - `instantiationToken` becomes [`ModelDescription::guid`] (what instantiation passes);
    /// - `derivative` and the `<ModelStructure>` entries name value references in FMI 3.0;
    ///   they are converted to the 1-based variable indices of FMI 2.0 (dependencies are not
    ///   read: `None`);
    /// - `numberOfEventIndicators` is the number of `<EventIndicator>` elements;
    /// - the default variability is FMI 3.0's (`continuous` for Float64, else `discrete`);
    /// - `causality="structuralParameter"` is read as a parameter;
    /// - `<TypeDefinitions>` are not read (FMI 3.0's are per type: `Float64Type`, ...).
    pub fn from_fmi3_xml(xml: &str) -> Result<ModelDescription, ModelDescriptionError> {
        let raw: Raw3ModelDescription =
            quick_xml::de::from_str(xml).map_err(|e| ModelDescriptionError::Xml(e.to_string()))?;
        raw.convert()
    }
}

/// FMI 2.0's `$interface` (`ModelExchange` or `CoSimulation`) from FMI 3.0's element `$raw`,
/// read with `$c`: the attributes both elements have, around the element's own (`$own`), in the
/// order the standard lists them, and `false` for FMI 2.0's `canNotUseMemoryManagementFunctions`,
/// which FMI 3.0 dropped.
macro_rules! interface3 {
    ($interface:ident, $c:ident, $raw:ident, { $($own:tt)* }) => {
        $interface {
            model_identifier: $c.required("modelIdentifier", $raw.model_identifier)?,
            needs_execution_tool: $c.flag("needsExecutionTool", &$raw.needs_execution_tool)?,
            $($own)*
            can_be_instantiated_only_once_per_process: $c.flag(
                "canBeInstantiatedOnlyOncePerProcess",
                &$raw.can_be_instantiated_only_once_per_process,
            )?,
            can_not_use_memory_management_functions: false,
            can_get_and_set_fmu_state: $c
                .flag("canGetAndSetFMUState", &$raw.can_get_and_set_fmu_state)?,
            can_serialize_fmu_state: $c
                .flag("canSerializeFMUState", &$raw.can_serialize_fmu_state)?,
            provides_directional_derivative: $c.flag(
                "providesDirectionalDerivatives",
                &$raw.provides_directional_derivatives,
            )?,
        }
    };
}

impl Raw3ModelDescription {
    fn convert(self) -> Result<ModelDescription, ModelDescriptionError> {
        let root = Ctx("fmiModelDescription");
        let fmi_version = root.required("fmiVersion", self.fmi_version)?;
        if !fmi_version.trim().starts_with("3.") {
            return Err(ModelDescriptionError::FmiVersion(fmi_version));
        }
        let model_name = root.required("modelName", self.model_name)?;
        let guid = root.required("instantiationToken", self.instantiation_token)?;
        let variable_naming_convention = root
            .keyword(
                "variableNamingConvention",
                &self.variable_naming_convention,
                NAMING,
            )?
            .unwrap_or_default();
        let model_exchange = match self.model_exchange {
            None => None,
            Some(me) => {
                let c = Ctx("ModelExchange");
                Some(interface3!(ModelExchange, c, me, {
                    completed_integrator_step_not_needed: !c.flag(
                        "needsCompletedIntegratorStep",
                        &me.needs_completed_integrator_step,
                    )?,
                }))
            }
        };
        let co_simulation = match self.co_simulation {
            None => None,
            Some(cs) => {
                let c = Ctx("CoSimulation");
                Some(interface3!(CoSimulation, c, cs, {
                    can_handle_variable_communication_step_size: c.flag(
                        "canHandleVariableCommunicationStepSize",
                        &cs.can_handle_variable_communication_step_size,
                    )?,
                    can_interpolate_inputs: false,
                    max_output_derivative_order: c
                        .parse(
                            "maxOutputDerivativeOrder",
                            &cs.max_output_derivative_order,
                            INT,
                        )?
                        .unwrap_or(0),
                    can_run_asynchronuously: false,
                    source_files: Vec::new(),
                }))
            }
        };
        if co_simulation.is_none() && model_exchange.is_none() {
            return Err(ModelDescriptionError::NoInterface);
        }
        let unit_definitions = convert_all(self.unit_definitions.map(|u| u.units), convert_unit)?;
        let log_categories = convert_log_categories(self.log_categories)?;
        let default_experiment = convert_default_experiment(self.default_experiment)?;

        let raw_vars = self
            .model_variables
            .ok_or_else(|| ModelDescriptionError::MissingElement("ModelVariables".into()))?
            .variables;
        let mut converted = Vec::with_capacity(raw_vars.len());
        let mut by_name = HashMap::with_capacity(raw_vars.len());
        // Value reference -> 1-based index, for `derivative` and <ModelStructure>.
        let mut by_vr: HashMap<u32, usize> = HashMap::with_capacity(raw_vars.len());
        for (i, rv) in raw_vars.into_iter().enumerate() {
            let (v, derivative) = convert_variable3(rv, i + 1)?;
            if by_name.insert(v.name.clone(), i).is_some() {
                return Err(ModelDescriptionError::DuplicateName(v.name));
            }
            by_vr.entry(v.value_reference).or_insert(i + 1);
            converted.push((v, derivative));
        }
        let n = converted.len();
        let index_of = |element: String, vr: u32| {
            by_vr
                .get(&vr)
                .copied()
                .ok_or(ModelDescriptionError::BadIndex {
                    element,
                    index: vr as usize,
                    count: n,
                })
        };
        let mut model_variables = Vec::with_capacity(n);
        for (mut v, derivative) in converted {
            if let (VariableKind::Real(a), Some(vr)) = (&mut v.kind, derivative) {
                let element = format!("Float64 \"{}\": derivative (a value reference)", v.name);
                a.derivative = Some(index_of(element, vr)? as u32);
            }
            model_variables.push(v);
        }

        let ms = self
            .model_structure
            .ok_or_else(|| ModelDescriptionError::MissingElement("ModelStructure".into()))?;
        let list =
            |l: Vec<Raw3Unknown>, what: &str| -> Result<Vec<Unknown>, ModelDescriptionError> {
                l.into_iter()
                    .map(|u| {
                        let ctx_name = format!("ModelStructure/{what}");
                        let c = Ctx(&ctx_name);
                        let vr = c.value_reference(u.value_reference)?;
                        Ok(Unknown {
                            index: index_of(format!("{ctx_name} (a value reference)"), vr)?,
                            dependencies: None,
                            dependencies_kind: None,
                        })
                    })
                    .collect()
            };
        let number_of_event_indicators = Some(ms.event_indicators.len() as u32);
        let model_structure = ModelStructure {
            outputs: list(ms.outputs, "Output")?,
            derivatives: list(ms.derivatives, "ContinuousStateDerivative")?,
            initial_unknowns: list(ms.initial_unknowns, "InitialUnknown")?,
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
            type_definitions: Vec::new(),
            log_categories,
            default_experiment,
            model_variables,
            model_structure,
            by_name,
        })
    }
}

/// One FMI 3.0 variable, and its `derivative` (a value reference, converted by the caller).
fn convert_variable3(
    v: Raw3Variable,
    index: usize,
) -> Result<(ScalarVariable, Option<u32>), ModelDescriptionError> {
    let (element, a) = match v {
        Raw3Variable::Float64(a) => ("Float64", a),
        Raw3Variable::Int32(a) => ("Int32", a),
        Raw3Variable::Boolean(a) => ("Boolean", a),
        Raw3Variable::String(a) => ("String", a),
        Raw3Variable::Float32(a) => ("Float32", a),
        Raw3Variable::Int8(a) => ("Int8", a),
        Raw3Variable::UInt8(a) => ("UInt8", a),
        Raw3Variable::Int16(a) => ("Int16", a),
        Raw3Variable::UInt16(a) => ("UInt16", a),
        Raw3Variable::UInt32(a) => ("UInt32", a),
        Raw3Variable::Int64(a) => ("Int64", a),
        Raw3Variable::UInt64(a) => ("UInt64", a),
        Raw3Variable::Binary(a) => ("Binary", a),
        Raw3Variable::Enumeration(a) => ("Enumeration", a),
        Raw3Variable::Clock(a) => ("Clock", a),
    };
    let name = Ctx(&format!("{element} #{index}")).required("name", a.name)?;
    let ctx_name = format!("{element} \"{name}\"");
    let c = Ctx(&ctx_name);
    if !matches!(element, "Float64" | "Int32" | "Boolean" | "String") {
        return Err(ModelDescriptionError::UnsupportedFmi3(format!(
            "{ctx_name}: only Float64, Int32, Boolean and String variables are read"
        )));
    }
    if !a.dimensions.is_empty() {
        return Err(ModelDescriptionError::UnsupportedFmi3(format!(
            "{ctx_name} is an array (<Dimension>); only scalar variables are read"
        )));
    }
    let value_reference = c.value_reference(a.value_reference)?;
    // FMI 3.0's causalities are FMI 2.0's and `structuralParameter`, read as a parameter.
    let causality = match a.causality.as_deref().map(str::trim) {
        Some("structuralParameter") => Causality::Parameter,
        _ => c
            .keyword("causality", &a.causality, CAUSALITIES)?
            .unwrap_or_default(),
    };
    let default_variability = if element == "Float64" {
        Variability::Continuous
    } else {
        Variability::Discrete
    };
    let variability = c
        .keyword("variability", &a.variability, VARIABILITIES)?
        .unwrap_or(default_variability);
    let initial = c.keyword("initial", &a.initial, INITIALS)?;
    let can_handle_multiple_set_per_time_instant = c.boolean(
        "canHandleMultipleSetPerTimeInstant",
        &a.can_handle_multiple_set_per_time_instant,
    )?;
    let derivative = match element {
        "Float64" => c.parse::<u32>("derivative", &a.derivative, INT)?,
        _ => None,
    };
    let ty = match element {
        "Float64" => VariableType::Real,
        "Int32" => VariableType::Integer,
        "Boolean" => VariableType::Boolean,
        _ => VariableType::String,
    };
    let start = match a.start_elements.into_iter().next() {
        Some(s) if ty == VariableType::String => s.value,
        _ => a.start,
    };
    let attrs = RawTypeAttrs {
        declared_type: a.declared_type,
        quantity: a.quantity,
        unit: a.unit,
        display_unit: a.display_unit,
        relative_quantity: a.relative_quantity,
        min: a.min,
        max: a.max,
        nominal: a.nominal,
        unbounded: a.unbounded,
        start,
        // A value reference in FMI 3.0: converted by the caller.
        derivative: None,
        reinit: a.reinit,
        items: Vec::new(),
    };
    let kind = convert_kind(ty, attrs, &c)?;
    Ok((
        ScalarVariable {
            name,
            value_reference,
            description: a.description,
            causality,
            variability,
            initial,
            can_handle_multiple_set_per_time_instant,
            kind,
        },
        derivative,
    ))
}
