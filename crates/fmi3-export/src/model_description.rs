//! The FMI 3.0 `modelDescription.xml` of an FMU, written from its FMI 2.0 one (parsed by
//! [`fmi2_schema`]): the FMI 2 XML stays the one source of truth for the variables, and the FMI
//! 3 archive says the same things in FMI 3 terms.
//!
//! - The same names, value references, descriptions, causality, variability, initial, start,
//!   min, max, nominal and units; Real becomes `Float64`, Integer `Int32`, String `String` (its
//!   start as a `<Start value>` element), Boolean and Enumeration keep their names.
//! - `instantiationToken` is the FMI 2 `guid` (the glue checks it against the same constant).
//! - The independent variable `time` that FMI 3 requires, its value reference
//!   [`crate::time_value_reference`]; value references shared across types are refused (FMI 3
//!   has one space for all).
//! - `<ModelStructure>`: `<Output>` and `<InitialUnknown>` by value reference instead of the FMI 2
//!   1-based index, their dependencies too (`derivative` likewise).
//! - `<ModelExchange>` (when the FMI 2 one has it) with the same capabilities, FMI 3's names
//!   (`needsCompletedIntegratorStep` is the negation of `completedIntegratorStepNotNeeded`);
//!   `<ContinuousStateDerivative>` from `<Derivatives>`; the `numberOfEventIndicators` event
//!   indicators as local Float64 variables ([`crate::event_indicator_name`], value references
//!   after `time`) listed as `<EventIndicator>`, which FMI 3 needs.
//! - `<CoSimulation>` with the same capabilities, named as FMI 3 names them
//!   (`canGetAndSetFMUState`, `providesDirectionalDerivatives`); the FMI 2 flags FMI 3 dropped
//!   (`canInterpolateInputs`, `canRunAsynchronuously`, `canNotUseMemoryManagementFunctions`) go,
//!   and `hasEventMode`, `providesIntermediateUpdate` are false: what the FMI 3 glue provides.
//! - Status names in descriptions (`fmi2Warning`, ...) become FMI 3's.

use fmi2_schema::{
    BaseUnit, DependencyKind, ModelDescription, SimpleTypeKind, Unknown, VariableKind,
};
use std::fmt::Write;

/// Why an FMI 2 model description has no FMI 3 Co-Simulation counterpart.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Fmi3XmlError {
    /// No `<CoSimulation>`: the FMI 3 archive declares Co-Simulation (and Model Exchange).
    NoCoSimulation,
    /// A `<ModelStructure>` index that names no variable.
    BadIndex(usize),
    /// Two variables share a value reference: FMI 2 numbers each type apart, FMI 3 all
    /// variables together.
    SharedValueReference { vr: u32, a: String, b: String },
    /// A variable is named like the independent variable FMI 3 adds.
    TimeNameTaken,
    /// A variable is named like an event indicator FMI 3 adds.
    EventIndicatorNameTaken(String),
}

impl std::fmt::Display for Fmi3XmlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fmi3XmlError::NoCoSimulation => f.write_str(
                "the FMI 2.0 model description declares no <CoSimulation>, which the FMI 3.0 \
                 archive is written for (Model Exchange beside it)",
            ),
            Fmi3XmlError::BadIndex(i) => write!(
                f,
                "ModelStructure index {i} names no variable of the FMI 2.0 model description"
            ),
            Fmi3XmlError::SharedValueReference { vr, a, b } => write!(
                f,
                "{a} and {b} share value reference {vr}, which FMI 3.0 does not allow across \
                 types: give them different ones"
            ),
            Fmi3XmlError::TimeNameTaken => write!(
                f,
                "a variable is named \"{}\", the name of the independent variable FMI 3.0 adds",
                crate::TIME_NAME
            ),
            Fmi3XmlError::EventIndicatorNameTaken(name) => write!(
                f,
                "a variable is named \"{name}\", the name of an event indicator FMI 3.0 adds"
            ),
        }
    }
}

impl std::error::Error for Fmi3XmlError {}

/// `s` as an XML attribute value (without the quotes).
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c => out.push(c),
        }
    }
    out
}

/// A description in FMI 3 terms: the FMI 2 status names become FMI 3's.
fn fmi3_text(s: &str) -> String {
    ["OK", "Warning", "Discard", "Error", "Fatal"]
        .iter()
        .fold(s.to_string(), |t, st| {
            t.replace(&format!("fmi2{st}"), &format!("fmi3{st}"))
        })
}

/// An `xs:double` that reads back as the same `f64` (shortest round-trip form).
fn num(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{x:?}")
    }
}

/// ` name="value"` when `value` is present.
fn attr<T: ToString>(out: &mut String, name: &str, value: Option<T>) {
    if let Some(v) = value {
        let _ = write!(out, " {name}=\"{}\"", esc(&v.to_string()));
    }
}

/// A `description` attribute, if there is one, as FMI 3 text ([`fmi3_text`]).
fn description(out: &mut String, text: Option<&str>) {
    attr(out, "description", text.map(fmi3_text));
}

/// The element `name` around what `item` writes of each of `items`; none when there are none.
fn section<T>(out: &mut String, name: &str, items: &[T], mut item: impl FnMut(&mut String, &T)) {
    if items.is_empty() {
        return;
    }
    let _ = writeln!(out, "\n  <{name}>");
    for i in items {
        item(out, i);
    }
    let _ = writeln!(out, "  </{name}>");
}

fn flag(out: &mut String, name: &str, value: bool) {
    let _ = write!(out, " {name}=\"{value}\"");
}

/// Writes the attributes `<ModelExchange>` and `<CoSimulation>` begin with alike, from the
/// fields of the same names in either interface of the FMI 2 model description.
macro_rules! common_attributes {
    ($out:expr, $interface:expr) => {{
        let (out, i) = ($out, $interface);
        attr(out, "modelIdentifier", Some(&i.model_identifier));
        flag(out, "needsExecutionTool", i.needs_execution_tool);
        flag(
            out,
            "canBeInstantiatedOnlyOncePerProcess",
            i.can_be_instantiated_only_once_per_process,
        );
        flag(out, "canGetAndSetFMUState", i.can_get_and_set_fmu_state);
        flag(out, "canSerializeFMUState", i.can_serialize_fmu_state);
        flag(
            out,
            "providesDirectionalDerivatives",
            i.provides_directional_derivative,
        );
        flag(out, "providesAdjointDerivatives", false);
    }};
}

fn base_unit(out: &mut String, b: &BaseUnit) {
    out.push_str("<BaseUnit");
    for (name, e) in [
        ("kg", b.kg),
        ("m", b.m),
        ("s", b.s),
        ("A", b.a),
        ("K", b.k),
        ("mol", b.mol),
        ("cd", b.cd),
        ("rad", b.rad),
    ] {
        if e != 0 {
            let _ = write!(out, " {name}=\"{e}\"");
        }
    }
    if b.factor != 1.0 {
        attr(out, "factor", Some(num(b.factor)));
    }
    if b.offset != 0.0 {
        attr(out, "offset", Some(num(b.offset)));
    }
    out.push_str("/>");
}

fn dependency_kind(k: DependencyKind) -> &'static str {
    match k {
        DependencyKind::Dependent => "dependent",
        DependencyKind::Constant => "constant",
        DependencyKind::Fixed => "fixed",
        DependencyKind::Tunable => "tunable",
        DependencyKind::Discrete => "discrete",
    }
}

/// The FMI 3.0 `modelDescription.xml` for the FMI 2.0 model description `md`.
pub fn from_fmi2(md: &ModelDescription) -> Result<String, Fmi3XmlError> {
    let cs = md
        .co_simulation
        .as_ref()
        .ok_or(Fmi3XmlError::NoCoSimulation)?;
    let vr_of = |index: usize| -> Result<u32, Fmi3XmlError> {
        index
            .checked_sub(1)
            .and_then(|i| md.model_variables.get(i))
            .map(|v| v.value_reference)
            .ok_or(Fmi3XmlError::BadIndex(index))
    };
    let n_event_indicators = if md.model_exchange.is_some() {
        md.number_of_event_indicators.unwrap_or(0) as usize
    } else {
        0
    };
    let indicator_names: Vec<String> = (0..n_event_indicators)
        .map(crate::event_indicator_name)
        .collect();
    let mut seen = std::collections::HashMap::new();
    for v in &md.model_variables {
        if v.name == crate::TIME_NAME {
            return Err(Fmi3XmlError::TimeNameTaken);
        }
        if indicator_names.contains(&v.name) {
            return Err(Fmi3XmlError::EventIndicatorNameTaken(v.name.clone()));
        }
        if let Some(other) = seen.insert(v.value_reference, &v.name) {
            return Err(Fmi3XmlError::SharedValueReference {
                vr: v.value_reference,
                a: other.clone(),
                b: v.name.clone(),
            });
        }
    }
    let time_vr = crate::time_value_reference(md.model_variables.iter().map(|v| v.value_reference));
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(
        "<!-- Generated from the FMI 2.0 modelDescription.xml by fmi3-export \
         (model_description::from_fmi2); edit that file, not this one. -->\n",
    );
    x.push_str("<fmiModelDescription\n  fmiVersion=\"3.0\"");
    attr(&mut x, "modelName", Some(&md.model_name));
    attr(&mut x, "instantiationToken", Some(&md.guid));
    description(&mut x, md.description.as_deref());
    attr(&mut x, "author", md.author.as_ref());
    attr(&mut x, "version", md.version.as_ref());
    attr(&mut x, "copyright", md.copyright.as_ref());
    attr(&mut x, "license", md.license.as_ref());
    attr(&mut x, "generationTool", md.generation_tool.as_ref());
    attr(
        &mut x,
        "generationDateAndTime",
        md.generation_date_and_time.as_ref(),
    );
    let naming = format!("{:?}", md.variable_naming_convention).to_lowercase();
    attr(&mut x, "variableNamingConvention", Some(naming));
    x.push_str(">\n");
    if let Some(me) = &md.model_exchange {
        x.push_str("\n  <ModelExchange");
        common_attributes!(&mut x, me);
        flag(
            &mut x,
            "needsCompletedIntegratorStep",
            !me.completed_integrator_step_not_needed,
        );
        flag(&mut x, "providesEvaluateDiscreteStates", false);
        x.push_str("/>\n");
    }
    x.push_str("\n  <CoSimulation");
    common_attributes!(&mut x, cs);
    flag(
        &mut x,
        "canHandleVariableCommunicationStepSize",
        cs.can_handle_variable_communication_step_size,
    );
    attr(
        &mut x,
        "maxOutputDerivativeOrder",
        Some(cs.max_output_derivative_order),
    );
    flag(&mut x, "providesIntermediateUpdate", false);
    flag(&mut x, "mightReturnEarlyFromDoStep", false);
    flag(&mut x, "hasEventMode", false);
    x.push_str("/>\n");

    section(&mut x, "UnitDefinitions", &md.unit_definitions, |x, u| {
        let _ = write!(x, "    <Unit name=\"{}\">", esc(&u.name));
        if let Some(b) = &u.base_unit {
            base_unit(x, b);
        }
        for d in &u.display_units {
            let _ = write!(x, "<DisplayUnit name=\"{}\"", esc(&d.name));
            if d.factor != 1.0 {
                attr(x, "factor", Some(num(d.factor)));
            }
            if d.offset != 0.0 {
                attr(x, "offset", Some(num(d.offset)));
            }
            x.push_str("/>");
        }
        x.push_str("</Unit>\n");
    });

    section(&mut x, "TypeDefinitions", &md.type_definitions, |x, t| {
        let name = esc(&t.name);
        let mut head = format!("name=\"{name}\"");
        description(&mut head, t.description.as_deref());
        match &t.kind {
            SimpleTypeKind::Real {
                quantity,
                unit,
                display_unit,
                relative_quantity,
                min,
                max,
                nominal,
                unbounded,
            } => {
                let _ = write!(x, "    <Float64Type {head}");
                attr(x, "quantity", quantity.as_ref());
                attr(x, "unit", unit.as_ref());
                attr(x, "displayUnit", display_unit.as_ref());
                if *relative_quantity {
                    flag(x, "relativeQuantity", true);
                }
                if *unbounded {
                    flag(x, "unbounded", true);
                }
                attr(x, "min", min.map(num));
                attr(x, "max", max.map(num));
                attr(x, "nominal", nominal.map(num));
                x.push_str("/>\n");
            }
            SimpleTypeKind::Integer { quantity, min, max } => {
                let _ = write!(x, "    <Int32Type {head}");
                attr(x, "quantity", quantity.as_ref());
                attr(x, "min", *min);
                attr(x, "max", *max);
                x.push_str("/>\n");
            }
            SimpleTypeKind::Boolean => {
                let _ = writeln!(x, "    <BooleanType {head}/>");
            }
            SimpleTypeKind::String => {
                let _ = writeln!(x, "    <StringType {head}/>");
            }
            SimpleTypeKind::Enumeration { quantity, items } => {
                let _ = write!(x, "    <EnumerationType {head}");
                attr(x, "quantity", quantity.as_ref());
                x.push_str(">\n");
                for i in items {
                    let _ = write!(
                        x,
                        "      <Item name=\"{}\" value=\"{}\"",
                        esc(&i.name),
                        i.value
                    );
                    description(x, i.description.as_deref());
                    x.push_str("/>\n");
                }
                x.push_str("    </EnumerationType>\n");
            }
        }
    });

    section(&mut x, "LogCategories", &md.log_categories, |x, c| {
        let _ = write!(x, "    <Category name=\"{}\"", esc(&c.name));
        description(x, c.description.as_deref());
        x.push_str("/>\n");
    });

    if let Some(d) = &md.default_experiment {
        x.push_str("\n  <DefaultExperiment");
        attr(&mut x, "startTime", d.start_time.map(num));
        attr(&mut x, "stopTime", d.stop_time.map(num));
        attr(&mut x, "tolerance", d.tolerance.map(num));
        attr(&mut x, "stepSize", d.step_size.map(num));
        x.push_str("/>\n");
    }

    x.push_str("\n  <ModelVariables>\n");
    let _ = writeln!(
        x,
        "    <Float64 name=\"{}\" valueReference=\"{time_vr}\" causality=\"independent\" \
         variability=\"continuous\" description=\"Simulation time (the independent variable \
         FMI 3.0 requires)\"/>",
        crate::TIME_NAME
    );
    for (k, name) in indicator_names.iter().enumerate() {
        let _ = writeln!(
            x,
            "    <Float64 name=\"{name}\" valueReference=\"{}\" causality=\"local\" \
             variability=\"continuous\" description=\"Event indicator {} of Model Exchange \
             (FMI 2.0 counts them, FMI 3.0 names them)\"/>",
            crate::event_indicator_value_reference(time_vr, k),
            k + 1
        );
    }
    for v in &md.model_variables {
        let element = match &v.kind {
            VariableKind::Real(_) => "Float64",
            VariableKind::Integer(_) => "Int32",
            VariableKind::Boolean(_) => "Boolean",
            VariableKind::String(_) => "String",
            VariableKind::Enumeration(_) => "Enumeration",
        };
        let _ = write!(
            x,
            "    <{element} name=\"{}\" valueReference=\"{}\"",
            esc(&v.name),
            v.value_reference
        );
        description(&mut x, v.description.as_deref());
        attr(&mut x, "causality", Some(v.causality.name()));
        attr(&mut x, "variability", Some(v.variability.name()));
        attr(&mut x, "initial", v.initial.map(|i| i.name()));
        attr(
            &mut x,
            "canHandleMultipleSetPerTimeInstant",
            v.can_handle_multiple_set_per_time_instant,
        );
        let mut string_start = None;
        match &v.kind {
            VariableKind::Real(a) => {
                attr(&mut x, "declaredType", a.declared_type.as_ref());
                attr(&mut x, "quantity", a.quantity.as_ref());
                attr(&mut x, "unit", a.unit.as_ref());
                attr(&mut x, "displayUnit", a.display_unit.as_ref());
                attr(&mut x, "relativeQuantity", a.relative_quantity);
                attr(&mut x, "unbounded", a.unbounded);
                attr(&mut x, "min", a.min.map(num));
                attr(&mut x, "max", a.max.map(num));
                attr(&mut x, "nominal", a.nominal.map(num));
                attr(&mut x, "start", a.start.map(num));
                if let Some(d) = a.derivative {
                    attr(&mut x, "derivative", Some(vr_of(d as usize)?));
                }
                if a.reinit {
                    flag(&mut x, "reinit", true);
                }
            }
            VariableKind::Integer(a) => {
                attr(&mut x, "declaredType", a.declared_type.as_ref());
                attr(&mut x, "quantity", a.quantity.as_ref());
                attr(&mut x, "min", a.min);
                attr(&mut x, "max", a.max);
                attr(&mut x, "start", a.start);
            }
            VariableKind::Boolean(a) => {
                attr(&mut x, "declaredType", a.declared_type.as_ref());
                attr(&mut x, "start", a.start);
            }
            VariableKind::String(a) => {
                attr(&mut x, "declaredType", a.declared_type.as_ref());
                string_start = a.start.as_ref();
            }
            VariableKind::Enumeration(a) => {
                attr(&mut x, "declaredType", Some(&a.declared_type));
                attr(&mut x, "quantity", a.quantity.as_ref());
                attr(&mut x, "min", a.min);
                attr(&mut x, "max", a.max);
                attr(&mut x, "start", a.start);
            }
        }
        match string_start {
            Some(s) => {
                let _ = writeln!(x, "><Start value=\"{}\"/></{element}>", esc(s));
            }
            None => x.push_str("/>\n"),
        }
    }
    x.push_str("  </ModelVariables>\n\n  <ModelStructure>\n");
    let unknown = |x: &mut String, element: &str, u: &Unknown| -> Result<(), Fmi3XmlError> {
        let _ = write!(x, "    <{element} valueReference=\"{}\"", vr_of(u.index)?);
        if let Some(deps) = &u.dependencies {
            let vrs = deps
                .iter()
                .map(|d| vr_of(*d).map(|vr| vr.to_string()))
                .collect::<Result<Vec<_>, _>>()?;
            let _ = write!(x, " dependencies=\"{}\"", vrs.join(" "));
        }
        if let Some(kinds) = &u.dependencies_kind {
            let kinds: Vec<&str> = kinds.iter().map(|k| dependency_kind(*k)).collect();
            let _ = write!(x, " dependenciesKind=\"{}\"", kinds.join(" "));
        }
        x.push_str("/>\n");
        Ok(())
    };
    for u in &md.model_structure.outputs {
        unknown(&mut x, "Output", u)?;
    }
    if md.model_exchange.is_some() {
        for u in &md.model_structure.derivatives {
            unknown(&mut x, "ContinuousStateDerivative", u)?;
        }
    }
    for u in &md.model_structure.initial_unknowns {
        unknown(&mut x, "InitialUnknown", u)?;
    }
    for k in 0..n_event_indicators {
        let _ = writeln!(
            x,
            "    <EventIndicator valueReference=\"{}\"/>",
            crate::event_indicator_value_reference(time_vr, k)
        );
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(x)
}
