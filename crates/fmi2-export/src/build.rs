//! For a model's `build.rs` (feature `build`): reads the model's `modelDescription.xml` with the
//! one parser of `fmi2-schema`, checks it against the rules of FMI 2.0 that matter to the glue,
//! and generates the Rust side of the interface that the binding `include!`s: the variable table
//! ([`crate::table::ModelInfo`]), the slot and value-reference constants, and the typed views
//! (module `vars`: one struct per role, `Inputs`, `Parameters`, `Outputs`, `States`, ..., with
//! one named field per variable and `load`/`store` on the glue's [`crate::model::Values`]).
//!
//! The XML is the one declaration of the interface: a binding that builds its `Outputs` with a
//! struct literal (and destructures its `Inputs` and `Parameters` without `..`) fails to compile,
//! naming the field, when the XML gains or loses a variable it has not been written for.
//!
//! A model crate keeps its XML in `modelDescription/modelDescription.xml` (the layout of every
//! FMU of this workspace), and its build script is then:
//!
//! ```no_run
//! // The `main` of a model's build.rs:
//! fmi2_export::build::generate();
//! ```
//!
//! [`generate_table`] takes another path. Any problem fails the build with a message that names
//! the variable.

use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

use fmi2_schema::{Causality, Initial, ModelDescription, ScalarVariable, Value, VariableType};

/// The four storage types of the glue, in the order of their arrays.
const STORAGE: [VariableType; 4] = [
    VariableType::Real,
    VariableType::Integer,
    VariableType::Boolean,
    VariableType::String,
];

/// Where a model crate keeps its model description, relative to its manifest.
pub const MODEL_DESCRIPTION: &str = "modelDescription/modelDescription.xml";
/// [`generate_table`] for the conventional layout, [`MODEL_DESCRIPTION`].
pub fn generate() {
    generate_table(MODEL_DESCRIPTION);
}

/// Reads `xml_path`, checks it, and writes the variable table, the constants and the typed
/// views to `$OUT_DIR/model_description.rs`. Panics with a message naming the problem: that is
/// how a build script fails.
pub fn generate_table(xml_path: &str) {
    println!("cargo:rerun-if-changed={xml_path}");
    println!("cargo:rerun-if-changed=build.rs");
    let fail = |msg: String| -> ! { panic!("\n\n{xml_path}: {msg}\n\n") };
    let xml = std::fs::read_to_string(xml_path)
        .unwrap_or_else(|e| fail(format!("cannot read the model description: {e}")));
    let md = ModelDescription::from_xml(&xml).unwrap_or_else(|e| fail(e.to_string()));
    if let Err(msg) = check(&md) {
        fail(msg);
    }
    let mut code = table_source(&md, xml_path);
    code.push_str(&views_source(&md, xml_path).unwrap_or_else(|e| fail(e)));
    let out = Path::new(&std::env::var("OUT_DIR").expect("OUT_DIR is set for build scripts"))
        .join("model_description.rs");
    std::fs::write(out, code).expect("write the generated table");
}

/// All the checks, as a message for the first problem.
pub fn check(md: &ModelDescription) -> Result<(), String> {
    if md.co_simulation.is_none() {
        return Err("the model description declares no <CoSimulation>".into());
    }
    check_variables(&md.model_variables)?;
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

/// Value references must be unique per storage type; inputs and parameters need a start value.
fn check_variables(vars: &[ScalarVariable]) -> Result<(), String> {
    let mut vrs = HashSet::new();
    for sv in vars {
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

/// Whether a variable (and whether it is a continuous state) belongs to a view.
type Member = fn(&ScalarVariable, bool) -> bool;

/// The roles of the typed views, in the order they are generated: the struct's name, what it
/// holds, and whether a variable belongs to it (`state`: some variable's `derivative` names it).
const ROLES: [(&str, &str, Member); 6] = [
    ("Inputs", "The inputs", |v, state| {
        !state && v.causality == Causality::Input
    }),
    ("Parameters", "The parameters", |v, state| {
        !state && v.causality == Causality::Parameter
    }),
    (
        "CalculatedParameters",
        "The calculated parameters",
        |v, state| !state && v.causality == Causality::CalculatedParameter,
    ),
    (
        "States",
        "The continuous states (the variables a `derivative` attribute names), whatever their \
         causality",
        |_, state| state,
    ),
    (
        "Outputs",
        "The outputs that are not continuous states",
        |v, state| !state && v.causality == Causality::Output,
    ),
    (
        "Locals",
        "The local variables that are not continuous states",
        |v, state| !state && v.causality == Causality::Local,
    ),
];

/// Words a field may not be (a raw identifier `r#...` is used for the others Rust reserves).
const NOT_RAW: [&str; 4] = ["self", "super", "crate", "Self"];
const KEYWORDS: [&str; 50] = [
    "as", "break", "const", "continue", "else", "enum", "extern", "false", "fn", "for", "if",
    "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "static",
    "struct", "trait", "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn",
    "abstract", "become", "box", "do", "final", "macro", "override", "priv", "typeof", "unsized",
    "virtual", "yield", "try", "gen", "union", "static",
];

/// The Rust field of variable `name`: its name in lower case, which must be an identifier.
fn field_name(name: &str) -> Result<String, String> {
    let f = name.to_lowercase();
    let ident = f
        .chars()
        .next()
        .is_some_and(|c| c == '_' || c.is_ascii_alphabetic())
        && f.chars().all(|c| c == '_' || c.is_ascii_alphanumeric());
    if !ident || NOT_RAW.contains(&f.as_str()) || f == "_" {
        return Err(format!(
            "variable `{name}`: its name in lower case, `{f}`, is no Rust field name, which the \
             typed views need (use letters, digits and `_`)"
        ));
    }
    Ok(if KEYWORDS.contains(&f.as_str()) {
        format!("r#{f}")
    } else {
        f
    })
}

/// The Rust type of a variable's field, and the storage array it is kept in.
fn field_type(ty: VariableType) -> (&'static str, &'static str) {
    match ty.access_type() {
        VariableType::Real => ("f64", "real"),
        VariableType::Boolean => ("bool", "boolean"),
        VariableType::String => ("String", "string"),
        _ => ("i32", "integer"),
    }
}

/// The typed views (module `vars`) and the value-reference constants (module `vr`).
fn views_source(md: &ModelDescription, xml_path: &str) -> Result<String, String> {
    let vars = &md.model_variables;
    // Slot of each variable in its storage array, as `table_source` numbers them.
    let mut next: BTreeMap<&str, usize> = BTreeMap::new();
    let slot: Vec<usize> = vars
        .iter()
        .map(|v| {
            let n = next.entry(field_type(v.variable_type()).1).or_insert(0);
            *n += 1;
            *n - 1
        })
        .collect();
    let is_state: Vec<bool> = (1..=vars.len())
        .map(|i| vars.iter().any(|v| v.derivative() == Some(i as u32)))
        .collect();
    // Fields and constants must stay apart after the change of case.
    let mut fields = BTreeMap::new();
    let mut consts = BTreeMap::new();
    for v in vars {
        for (map, key) in [
            (&mut fields, field_name(&v.name)?),
            (&mut consts, v.name.to_uppercase()),
        ] {
            if let Some(other) = map.insert(key.clone(), v.name.as_str()) {
                return Err(format!(
                    "variables `{other}` and `{}` are both `{key}` in the generated Rust",
                    v.name
                ));
            }
        }
    }
    let mut code = format!(
        "/// The value reference of every variable of `{xml_path}`, by name in upper case.\n\
         #[allow(dead_code)]\npub mod vr {{\n"
    );
    for v in vars {
        let _ = writeln!(
            code,
            "    /// `{}` ({}).\n    pub const {}: u32 = {};",
            v.name,
            v.variable_type().name(),
            v.name.to_uppercase(),
            v.value_reference
        );
    }
    let _ = writeln!(
        code,
        "}}\n\n/// Typed views of the variables of `{xml_path}`: per role one struct with a field per \
         variable (its name in lower case), read from and written to the glue's value arrays at \
         constant slots.\n#[allow(dead_code)]\npub mod vars {{\n    use ::fmi2_export::model::Values;\n"
    );
    for (view, what, member) in ROLES {
        let members: Vec<usize> = (0..vars.len())
            .filter(|&i| member(&vars[i], is_state[i]))
            .collect();
        if members.is_empty() {
            continue;
        }
        let has_string = members
            .iter()
            .any(|&i| field_type(vars[i].variable_type()).1 == "string");
        let mut decl = String::new();
        let mut load = String::new();
        let mut store = String::new();
        let mut names = Vec::new();
        let mut reals = Vec::new();
        let mut real_vrs = Vec::new();
        let mut real_slots = Vec::new();
        let mut arrays = Vec::new();
        for &i in &members {
            let v = &vars[i];
            let f = field_name(&v.name)?;
            let (ty, array) = field_type(v.variable_type());
            if !arrays.contains(&array) {
                arrays.push(array);
            }
            let doc = format!(
                "`{}` ({}, value reference {}{}){}{}",
                v.name,
                v.variable_type().name(),
                v.value_reference,
                md.unit_of(v).map(|u| format!(", {u}")).unwrap_or_default(),
                if v.description.is_some() { ": " } else { "" },
                v.description.as_deref().unwrap_or_default()
            );
            let _ = writeln!(decl, "        #[doc = {doc:?}]\n        pub {f}: {ty},");
            let k = slot[i];
            if array == "string" {
                let _ = writeln!(load, "            {f}: {array}[{k}].clone(),");
                let _ = writeln!(store, "        {array}[{k}].clone_from(&self.{f});");
            } else {
                let _ = writeln!(load, "            {f}: {array}[{k}],");
                let _ = writeln!(store, "        {array}[{k}] = self.{f};");
            }
            names.push(format!("{:?}", v.name));
            if array == "real" {
                reals.push(format!("self.{f}"));
                real_vrs.push(v.value_reference.to_string());
                real_slots.push(k.to_string());
            }
        }
        // One bounds check per array: after `&a[..n]` the constant slots below n need none.
        let n_of = |array: &str| next.get(array).copied().unwrap_or(0);
        let slices = |m: &str| -> String {
            arrays
                .iter()
                .map(|a| format!("            let {a} = &{m}values.{a}[..{}];\n", n_of(a)))
                .collect()
        };
        let derives = if has_string {
            "Clone, Debug, PartialEq"
        } else {
            "Clone, Copy, Debug, PartialEq"
        };
        let n = members.len();
        let nr = reals.len();
        let _ = write!(
            code,
            "    /// {what} of the model description, one field per variable, in its order.\n    \
             #[derive({derives})]\n    pub struct {view} {{\n{decl}    }}\n\n    \
             impl {view} {{\n        \
             /// The names of the variables, in the order of the fields.\n        \
             pub const NAMES: [&'static str; {n}] = [{}];\n        \
             /// The value references of the Real fields, in the order of [`Self::reals`].\n        \
             pub const REAL_VRS: [u32; {nr}] = [{}];\n        \
             /// The slots of the Real fields in the Real array, in the same order.\n        \
             pub const REAL_SLOTS: [usize; {nr}] = [{}];\n\n        \
             /// The variables as `values` holds them.\n        #[inline(always)]\n        \
             pub fn load(values: &Values) -> Self {{\n{}        Self {{\n{load}        }}\n        }}\n\n        \
             /// Writes the fields into `values`.\n        #[inline(always)]\n        \
             pub fn store(&self, values: &mut Values) {{\n{}{store}        }}\n\n        \
             /// The Real fields, in the order of the variables.\n        \
             pub fn reals(&self) -> [f64; {nr}] {{\n            [{}]\n        }}\n    }}\n\n",
            names.join(", "),
            real_vrs.join(", "),
            real_slots.join(", "),
            slices(""),
            slices("mut "),
            reals.join(", "),
        );
    }
    code.push_str("}\n");
    Ok(code)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model description with `vars` (ScalarVariable elements) and ModelStructure `structure`.
    fn md(vars: &str, structure: &str) -> ModelDescription {
        let xml = format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{{0}}">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>{vars}</ModelVariables>
  <ModelStructure>{structure}</ModelStructure>
</fmiModelDescription>"#
        );
        ModelDescription::from_xml(&xml).expect("a model description")
    }

    const VARS: &str = r#"
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="type" valueReference="1" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="s" valueReference="2" causality="output" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="ds" valueReference="3" causality="output" initial="calculated"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="0" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>"#;

    const STRUCTURE: &str =
        r#"<Outputs><Unknown index="3"/><Unknown index="4"/><Unknown index="5"/></Outputs>"#;

    /// One view per role, the states apart from the outputs, keywords as raw identifiers, the
    /// slots of each storage type.
    #[test]
    fn views_are_the_roles_of_the_xml() {
        let code = views_source(&md(VARS, STRUCTURE), "m.xml").unwrap();
        assert!(code.contains("pub struct Inputs {"), "{code}");
        assert!(code.contains("pub r#type: i32,"), "{code}");
        assert!(code.contains("pub const NAMES: [&'static str; 1] = [\"s\"];"));
        assert!(code.contains("pub const NAMES: [&'static str; 2] = [\"ds\", \"on\"];"));
        assert!(code.contains("ds: real[2],") && code.contains("on: boolean[0],"));
        assert!(code.contains("pub const REAL_VRS: [u32; 1] = [3];"));
        assert!(!code.contains("pub struct Locals"), "no empty views");
        assert!(code.contains("pub const TYPE: u32 = 1;"));
    }

    #[test]
    fn names_that_meet_in_rust_are_refused() {
        let vars = VARS.replace("name=\"s\"", "name=\"U\"");
        let err = views_source(&md(&vars, STRUCTURE), "m.xml").unwrap_err();
        assert!(err.contains("`u` and `U`"), "{err}");
        let vars = VARS.replace("name=\"s\"", "name=\"x.y\"");
        let err = views_source(&md(&vars, STRUCTURE), "m.xml").unwrap_err();
        assert!(err.contains("`x.y`"), "{err}");
    }
}
