//! For a model's `build.rs` (feature `build`): reads the model's `modelDescription.xml` with the
//! one parser of `fmi2-schema`, checks it against the variables the model's binding implements
//! and against the rules of FMI 2.0 that matter to the glue, and generates the Rust variable
//! table ([`crate::table::ModelInfo`]) that the binding `include!`s.
//!
//! A model crate keeps its XML in `modelDescription/modelDescription.xml` and the variables its
//! binding implements in `src/interface.rs` (the layout of every FMU of this workspace), and its
//! build script is then:
//!
//! ```no_run
//! // build.rs of a model
//! include!("src/interface.rs"); // pub const EXPECTED_VARIABLES: &[(&str, &str, &str, &str)]
//! fn main() {
//!     fmi2_export::build::generate(EXPECTED_VARIABLES);
//! }
//! ```
//!
//! [`generate_table`] takes other paths.
//!
//! Any disagreement fails the build with a message that names the variable.

use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

use fmi2_schema::{Causality, Initial, ModelDescription, ScalarVariable, Value, VariableType};

/// `(name, type, causality, variability)` of a variable, as a binding declares it implements.
pub type Expected = (&'static str, &'static str, &'static str, &'static str);

/// The four storage types of the glue, in the order of their arrays.
const STORAGE: [VariableType; 4] = [
    VariableType::Real,
    VariableType::Integer,
    VariableType::Boolean,
    VariableType::String,
];

/// Where a model crate keeps its model description, relative to its manifest.
pub const MODEL_DESCRIPTION: &str = "modelDescription/modelDescription.xml";
/// Where a model crate declares the variables its binding implements (`EXPECTED_VARIABLES`).
pub const INTERFACE: &str = "src/interface.rs";

/// [`generate_table`] for the conventional layout: [`MODEL_DESCRIPTION`] checked against
/// `expected`, declared in [`INTERFACE`].
pub fn generate(expected: &[Expected]) {
    generate_table(MODEL_DESCRIPTION, &[INTERFACE], expected);
}

/// Reads `xml_path`, checks it against `expected`, and writes the variable table to
/// `$OUT_DIR/model_description.rs`. `watch` are further files whose change must rerun the build
/// script (the binding's interface file). Panics with a message naming the problem: that is how
/// a build script fails.
pub fn generate_table(xml_path: &str, watch: &[&str], expected: &[Expected]) {
    println!("cargo:rerun-if-changed={xml_path}");
    println!("cargo:rerun-if-changed=build.rs");
    for w in watch {
        println!("cargo:rerun-if-changed={w}");
    }
    let fail = |msg: String| -> ! { panic!("\n\n{xml_path}: {msg}\n\n") };
    let xml = std::fs::read_to_string(xml_path)
        .unwrap_or_else(|e| fail(format!("cannot read the model description: {e}")));
    let md = ModelDescription::from_xml(&xml).unwrap_or_else(|e| fail(e.to_string()));
    if let Err(msg) = check(&md, expected) {
        fail(msg);
    }
    let code = table_source(&md, xml_path);
    let out = Path::new(&std::env::var("OUT_DIR").expect("OUT_DIR is set for build scripts"))
        .join("model_description.rs");
    std::fs::write(out, code).expect("write the generated table");
}

/// All the checks, as a message for the first problem.
pub fn check(md: &ModelDescription, expected: &[Expected]) -> Result<(), String> {
    if md.co_simulation.is_none() {
        return Err("the model description declares no <CoSimulation>".into());
    }
    check_against_binding(&md.model_variables, expected)?;
    check_model_structure(md)?;
    model_exchange_states(md).map(|_| ())
}

/// With `<ModelExchange>`: its identifier is that of `<CoSimulation>` (one binary), and the
/// continuous states are the Real variables that ModelStructure/Derivatives names through the
/// `derivative` attribute of each derivative, every such variable listed. Returns
/// `(state, derivative)` positions in ModelVariables (0-based), in the order of Derivatives;
/// `None` without `<ModelExchange>`.
fn model_exchange_states(md: &ModelDescription) -> Result<Option<Vec<(usize, usize)>>, String> {
    let Some(me_id) = md.model_exchange.as_ref().map(|m| &m.model_identifier) else {
        return Ok(None);
    };
    let cs = md.co_simulation.as_ref().expect("checked");
    if *me_id != cs.model_identifier {
        return Err(format!(
            "<ModelExchange modelIdentifier=\"{me_id}\"> differs from <CoSimulation \
             modelIdentifier=\"{}\">: the glue exports both from one binary",
            cs.model_identifier
        ));
    }
    let vars = &md.model_variables;
    let mut pairs = Vec::new();
    for u in &md.model_structure.derivatives {
        let der = &vars[u.index - 1];
        let Some(state) = der.derivative() else {
            return Err(format!(
                "ModelStructure/Derivatives lists `{}`, which has no derivative attribute",
                der.name
            ));
        };
        let state = state as usize;
        if state == 0 || state > vars.len() {
            return Err(format!(
                "`{}`: derivative=\"{state}\" is not a variable index",
                der.name
            ));
        }
        for v in [der, &vars[state - 1]] {
            if v.variable_type() != VariableType::Real {
                return Err(format!(
                    "`{}`: a continuous state or derivative must be Real",
                    v.name
                ));
            }
        }
        pairs.push((state - 1, u.index - 1));
    }
    for (i, v) in vars.iter().enumerate() {
        if v.derivative().is_some() && !pairs.iter().any(|p| p.1 == i) {
            return Err(format!(
                "`{}` has a derivative attribute but is not in ModelStructure/Derivatives",
                v.name
            ));
        }
    }
    Ok(Some(pairs))
}

/// The XML and the binding must declare the same variables, with the same type, causality and
/// variability; value references must be unique per storage type; inputs and parameters need a
/// start value.
fn check_against_binding(vars: &[ScalarVariable], expected: &[Expected]) -> Result<(), String> {
    let mut by_name = BTreeMap::new();
    let mut vrs = HashSet::new();
    for sv in vars {
        by_name.insert(sv.name.as_str(), sv);
        let ty = sv.variable_type().access_type();
        if !vrs.insert((ty, sv.value_reference)) {
            return Err(format!(
                "variable `{}`: value reference {} is already used by another {ty} variable",
                sv.name, sv.value_reference
            ));
        }
        let needs_start = matches!(sv.causality, Causality::Input | Causality::Parameter)
            || matches!(sv.initial, Some(Initial::Exact | Initial::Approx));
        if needs_start && sv.start().is_none() {
            return Err(format!(
                "variable `{}` ({}) needs a start value",
                sv.name, sv.causality
            ));
        }
    }
    for (name, ty, causality, variability) in expected {
        let Some(sv) = by_name.get(name) else {
            return Err(format!(
                "the model implements variable `{name}` ({ty}, {causality}, {variability}), \
                 but the XML does not declare it"
            ));
        };
        for (what, model, xml) in [
            ("type", *ty, sv.variable_type().name()),
            ("causality", *causality, sv.causality.name()),
            ("variability", *variability, sv.variability.name()),
        ] {
            if model != xml {
                return Err(format!(
                    "variable `{name}`: the model implements {what} {model:?}, the XML says {xml:?}"
                ));
            }
        }
    }
    for sv in vars {
        if !expected.iter().any(|e| e.0 == sv.name) {
            return Err(format!(
                "the XML declares variable `{}`, which the model does not implement",
                sv.name
            ));
        }
    }
    Ok(())
}

/// Outputs must list every output, in order; output dependencies must be inputs or, with
/// `<ModelExchange>`, continuous states (the knowns of continuous-time mode, FMI 2.0 section
/// 2.2.8);
/// InitialUnknowns dependencies must be inputs or exact-initial variables; every output whose
/// initial is calculated or approx must be an InitialUnknown.
fn check_model_structure(md: &ModelDescription) -> Result<(), String> {
    let vars = &md.model_variables;
    let ms = &md.model_structure;
    let outputs: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    let listed: Vec<usize> = ms.outputs.iter().map(|u| u.index).collect();
    if listed != outputs {
        return Err(format!(
            "ModelStructure/Outputs lists indices {listed:?}, but the outputs are at {outputs:?}"
        ));
    }
    let var = |i: usize| &vars[i - 1];
    // 1-based indices of the continuous states.
    let states: Vec<usize> = model_exchange_states(md)?
        .unwrap_or_default()
        .iter()
        .map(|(state, _)| state + 1)
        .collect();
    for u in &ms.outputs {
        for &d in u.dependencies.iter().flatten() {
            if var(d).causality != Causality::Input && !states.contains(&d) {
                return Err(format!(
                    "ModelStructure/Outputs: `{}` depends on `{}`, which is neither an input \
                     nor a continuous state",
                    var(u.index).name,
                    var(d).name
                ));
            }
        }
    }
    let initial: Vec<usize> = ms.initial_unknowns.iter().map(|u| u.index).collect();
    for &i in &outputs {
        let v = var(i);
        let init = v.effective_initial().unwrap_or(Initial::Calculated);
        if init != Initial::Exact && !initial.contains(&i) {
            return Err(format!(
                "output `{}` has initial={:?} but is not in ModelStructure/InitialUnknowns",
                v.name,
                init.name()
            ));
        }
    }
    for u in &ms.initial_unknowns {
        for &d in u.dependencies.iter().flatten() {
            let dv = var(d);
            let exact =
                dv.causality == Causality::Input || dv.effective_initial() == Some(Initial::Exact);
            if !exact {
                return Err(format!(
                    "ModelStructure/InitialUnknowns: `{}` depends on `{}`, which is neither an \
                     input nor a variable with initial=\"exact\"",
                    var(u.index).name,
                    dv.name
                ));
            }
        }
    }
    Ok(())
}

/// `Causality::Parameter` from `"parameter"`, and likewise.
fn variant(kind: &str, keyword: &str) -> String {
    let mut c = keyword.chars();
    let first = c.next().map(|f| f.to_ascii_uppercase()).unwrap_or_default();
    format!("{kind}::{first}{}", c.as_str())
}

fn start_code(v: &Value) -> String {
    match v {
        Value::Real(x) => format!("Start::Real({x:?})"),
        Value::Integer(i) => format!("Start::Integer({i})"),
        Value::Boolean(b) => format!("Start::Boolean({b})"),
        Value::String(s) => format!("Start::String({s:?})"),
    }
}

fn opt_f64(v: Option<Value>) -> String {
    match v.and_then(|v| v.as_f64()) {
        Some(x) => format!("Some({x:?})"),
        None => "None".into(),
    }
}

fn module_name(ty: VariableType) -> &'static str {
    match ty {
        VariableType::Real => "real",
        VariableType::Integer | VariableType::Enumeration => "integer",
        VariableType::Boolean => "boolean",
        VariableType::String => "string",
    }
}

/// The Rust source of the table: `MODEL_INFO`, and one module of slot constants per type.
fn table_source(md: &ModelDescription, xml_path: &str) -> String {
    let vars = &md.model_variables;
    let mut slots: BTreeMap<&str, usize> = BTreeMap::new();
    let mut by_vr: BTreeMap<&str, Vec<u16>> = BTreeMap::new();
    let mut specs = String::new();
    let mut consts: BTreeMap<&str, String> = BTreeMap::new();
    for (pos, sv) in vars.iter().enumerate() {
        let ty = sv.variable_type().access_type();
        let module = module_name(ty);
        let slot = slots.entry(module).or_insert(0);
        let table = by_vr.entry(module).or_default();
        let vr = sv.value_reference as usize;
        if table.len() <= vr {
            table.resize(vr + 1, u16::MAX);
        }
        table[vr] = pos as u16;
        let initial = sv.effective_initial().unwrap_or(Initial::Exact);
        let _ = writeln!(
            specs,
            "    VarSpec {{ name: {:?}, value_reference: {}, ty: VariableType::{ty:?}, causality: {}, \
             variability: {}, initial: {}, start: {}, min: {}, max: {}, unit: {}, slot: {} }},",
            sv.name,
            sv.value_reference,
            variant("Causality", sv.causality.name()),
            variant("Variability", sv.variability.name()),
            variant("Initial", initial.name()),
            sv.start()
                .map(|s| format!("Some({})", start_code(&s)))
                .unwrap_or_else(|| "None".into()),
            opt_f64(sv.min()),
            opt_f64(sv.max()),
            md.unit_of(sv)
                .map(|u| format!("Some({u:?})"))
                .unwrap_or_else(|| "None".into()),
            slot
        );
        let _ = writeln!(
            consts.entry(module).or_default(),
            "    /// `{}` (value reference {}).\n    pub const {}: usize = {};",
            sv.name,
            sv.value_reference,
            sv.name.to_uppercase(),
            slot
        );
        *slot += 1;
    }
    let cats: Vec<String> = md
        .log_categories
        .iter()
        .map(|c| format!("{:?}", c.name))
        .collect();
    let table = |m: &str| format!("&{:?}", by_vr.get(m).cloned().unwrap_or_default());
    let n = |m: &str| slots.get(m).copied().unwrap_or(0);
    let cs = md.co_simulation.as_ref().expect("checked");
    let mut code = String::new();
    let _ = writeln!(
        code,
        "// Generated by fmi2_export::build from {xml_path}. Do not edit.\n\
         /// The variable table of `{xml_path}`.\n\
         pub static MODEL_INFO: ModelInfo = ModelInfo {{\n    model_name: {:?},\n    \
         model_identifier: {:?},\n    guid: {:?},\n    log_categories: &[{}],\n    \
         variables: &VARIABLES,\n    real_by_vr: {},\n    integer_by_vr: {},\n    \
         boolean_by_vr: {},\n    string_by_vr: {},\n    n_real: {},\n    n_integer: {},\n    \
         n_boolean: {},\n    n_string: {},\n}};\n",
        md.model_name,
        cs.model_identifier,
        md.guid,
        cats.join(", "),
        table("real"),
        table("integer"),
        table("boolean"),
        table("string"),
        n("real"),
        n("integer"),
        n("boolean"),
        n("string"),
    );
    let _ = writeln!(
        code,
        "static VARIABLES: [VarSpec; {}] = [\n{specs}];\n",
        vars.len()
    );
    // The Real slot of each variable position (the storage order of the loop above).
    let real_slot = |pos: usize| {
        vars[..pos]
            .iter()
            .filter(|v| v.variable_type().access_type() == VariableType::Real)
            .count()
    };
    let me = match model_exchange_states(md).expect("checked") {
        Some(pairs) => format!(
            "Some(&MeInfo {{ states: &{:?}, derivatives: &{:?}, n_event_indicators: {} }})",
            pairs.iter().map(|p| real_slot(p.0)).collect::<Vec<_>>(),
            pairs.iter().map(|p| real_slot(p.1)).collect::<Vec<_>>(),
            md.number_of_event_indicators.unwrap_or(0)
        ),
        None => "None".into(),
    };
    let _ = writeln!(
        code,
        "/// The Model Exchange interface of `{xml_path}` (`None`: Co-Simulation only).\n\
         pub const MODEL_EXCHANGE: Option<&MeInfo> = {me};\n"
    );
    for ty in STORAGE {
        let module = module_name(ty);
        let _ = writeln!(
            code,
            "/// Slots of the {ty} variables in the {ty} storage array.\n\
             #[allow(dead_code)]\npub mod {module} {{\n{}}}\n",
            consts.get(module).cloned().unwrap_or_default()
        );
    }
    code
}
