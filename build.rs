//! Reads `modelDescription/modelDescription.xml` (the single source of truth for the FMU's
//! variables), checks it against the variables the model binding implements
//! (`src/vehicle/interface.rs`) and against the rules of FMI 2.0 that matter to the glue, and
//! generates the Rust variable table `$OUT_DIR/model_description.rs`.
//!
//! Any disagreement fails the build with a message that names the variable.

use serde::Deserialize;
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

include!("src/vehicle/interface.rs");

const XML_PATH: &str = "modelDescription/modelDescription.xml";

#[derive(Deserialize)]
struct Md {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "CoSimulation")]
    co_simulation: Cs,
    #[serde(rename = "LogCategories", default)]
    log_categories: Option<LogCategories>,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Deserialize)]
struct Cs {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
}

#[derive(Deserialize)]
struct LogCategories {
    #[serde(rename = "Category", default)]
    category: Vec<Category>,
}

#[derive(Deserialize)]
struct Category {
    #[serde(rename = "@name")]
    name: String,
}

#[derive(Deserialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    scalar_variable: Vec<Sv>,
}

#[derive(Deserialize)]
struct Sv {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@causality", default = "default_causality")]
    causality: String,
    #[serde(rename = "@variability", default = "default_variability")]
    variability: String,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "Real")]
    real: Option<TypeAttrs>,
    #[serde(rename = "Integer")]
    integer: Option<TypeAttrs>,
    #[serde(rename = "Boolean")]
    boolean: Option<TypeAttrs>,
    #[serde(rename = "String")]
    string: Option<TypeAttrs>,
}

#[derive(Deserialize)]
struct TypeAttrs {
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@min")]
    min: Option<String>,
    #[serde(rename = "@max")]
    max: Option<String>,
    #[serde(rename = "@unit")]
    unit: Option<String>,
}

#[derive(Deserialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Option<Unknowns>,
}

#[derive(Deserialize)]
struct Unknowns {
    #[serde(rename = "Unknown", default)]
    unknown: Vec<Unknown>,
}

#[derive(Deserialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
}

fn default_causality() -> String {
    "local".into()
}
fn default_variability() -> String {
    "continuous".into()
}

/// Stop the build with a message that says where the problem is.
fn fail(msg: String) -> ! {
    panic!("\n\n{XML_PATH}: {msg}\n\n");
}

fn main() {
    println!("cargo:rerun-if-changed={XML_PATH}");
    println!("cargo:rerun-if-changed=src/vehicle/interface.rs");
    println!("cargo:rerun-if-changed=build.rs");

    let xml = std::fs::read_to_string(XML_PATH)
        .unwrap_or_else(|e| fail(format!("cannot read the model description: {e}")));
    let md: Md = quick_xml::de::from_str(&xml)
        .unwrap_or_else(|e| fail(format!("cannot parse the model description: {e}")));
    if md.fmi_version != "2.0" {
        fail(format!("fmiVersion is {:?}, not \"2.0\"", md.fmi_version));
    }
    let vars = &md.model_variables.scalar_variable;
    check_against_binding(vars);
    check_model_structure(vars, &md.model_structure);

    let code = generate(&md);
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("model_description.rs");
    std::fs::write(out, code).unwrap();
}

fn type_of(sv: &Sv) -> (&'static str, &TypeAttrs) {
    let mut found = vec![];
    if let Some(t) = &sv.real {
        found.push(("Real", t));
    }
    if let Some(t) = &sv.integer {
        found.push(("Integer", t));
    }
    if let Some(t) = &sv.boolean {
        found.push(("Boolean", t));
    }
    if let Some(t) = &sv.string {
        found.push(("String", t));
    }
    match found.as_slice() {
        [one] => *one,
        _ => fail(format!(
            "variable `{}` must have exactly one of <Real>, <Integer>, <Boolean>, <String>",
            sv.name
        )),
    }
}

/// The XML and `src/vehicle/interface.rs` must declare the same variables, with the same type,
/// causality and variability; value references must be unique per type; start values must parse.
fn check_against_binding(vars: &[Sv]) {
    let mut by_name = BTreeMap::new();
    let mut vrs = HashSet::new();
    for sv in vars {
        if by_name.insert(sv.name.as_str(), sv).is_some() {
            fail(format!("variable `{}` is declared twice", sv.name));
        }
        let (ty, attrs) = type_of(sv);
        if !vrs.insert((ty, sv.value_reference)) {
            fail(format!(
                "variable `{}`: value reference {} is already used by another {ty} variable",
                sv.name, sv.value_reference
            ));
        }
        if !matches!(ty, "Real" | "Boolean") {
            fail(format!(
                "variable `{}` is {ty}; the glue stores Real and Boolean variables only",
                sv.name
            ));
        }
        if let Some(s) = &attrs.start {
            parse_start(&sv.name, ty, s);
        }
        for (what, val) in [("min", &attrs.min), ("max", &attrs.max)] {
            if let Some(v) = val {
                v.parse::<f64>().unwrap_or_else(|_| {
                    fail(format!(
                        "variable `{}`: {what}={v:?} is not a number",
                        sv.name
                    ))
                });
            }
        }
        let needs_start = sv.causality == "input"
            || sv.causality == "parameter"
            || matches!(sv.initial.as_deref(), Some("exact" | "approx"));
        if needs_start && attrs.start.is_none() {
            fail(format!(
                "variable `{}` ({}) needs a start value",
                sv.name, sv.causality
            ));
        }
    }
    for (name, ty, causality, variability) in EXPECTED_VARIABLES {
        let Some(sv) = by_name.get(name) else {
            fail(format!(
                "the model implements variable `{name}` ({ty}, {causality}, {variability}), \
                 but the XML does not declare it"
            ));
        };
        let (xml_ty, _) = type_of(sv);
        for (what, model, xml) in [
            ("type", *ty, xml_ty),
            ("causality", *causality, sv.causality.as_str()),
            ("variability", *variability, sv.variability.as_str()),
        ] {
            if model != xml {
                fail(format!(
                    "variable `{name}`: the model implements {what} {model:?}, the XML says {xml:?}"
                ));
            }
        }
    }
    for sv in vars {
        if !EXPECTED_VARIABLES.iter().any(|e| e.0 == sv.name) {
            fail(format!(
                "the XML declares variable `{}`, which the model does not implement \
                 (src/vehicle/interface.rs)",
                sv.name
            ));
        }
    }
}

fn parse_start(name: &str, ty: &str, s: &str) -> String {
    match ty {
        "Real" => {
            let v: f64 = s
                .parse()
                .unwrap_or_else(|_| fail(format!("variable `{name}`: start={s:?} is not a Real")));
            format!("Start::Real({v:?})")
        }
        "Boolean" => match s {
            "true" | "1" => "Start::Boolean(true)".into(),
            "false" | "0" => "Start::Boolean(false)".into(),
            _ => fail(format!("variable `{name}`: start={s:?} is not a Boolean")),
        },
        _ => unreachable!(),
    }
}

/// Outputs must list every output, in order; dependencies must be valid indices of inputs
/// (Outputs) or of inputs and exact-initial variables (InitialUnknowns); every output whose
/// initial is calculated or approx must be an InitialUnknown.
fn check_model_structure(vars: &[Sv], ms: &ModelStructure) {
    let outputs: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == "output")
        .map(|(i, _)| i + 1)
        .collect();
    let listed: Vec<usize> = ms
        .outputs
        .as_ref()
        .map(|o| o.unknown.iter().map(|u| u.index).collect())
        .unwrap_or_default();
    if listed != outputs {
        fail(format!(
            "ModelStructure/Outputs lists indices {listed:?}, but the outputs are at {outputs:?}"
        ));
    }
    let name_at = |i: usize| -> &str {
        vars.get(i.wrapping_sub(1))
            .map(|v| v.name.as_str())
            .unwrap_or_else(|| {
                fail(format!(
                    "ModelStructure refers to index {i}, which does not exist"
                ))
            })
    };
    let deps = |u: &Unknown| -> Vec<usize> {
        u.dependencies
            .as_deref()
            .unwrap_or("")
            .split_whitespace()
            .map(|d| {
                d.parse().unwrap_or_else(|_| {
                    fail(format!(
                        "ModelStructure: dependency {d:?} of `{}` is not an index",
                        name_at(u.index)
                    ))
                })
            })
            .collect()
    };
    for u in ms.outputs.iter().flat_map(|o| &o.unknown) {
        for d in deps(u) {
            let dv = &vars[name_index(vars, name_at(d))];
            if dv.causality != "input" {
                fail(format!(
                    "ModelStructure/Outputs: `{}` depends on `{}`, which is not an input",
                    name_at(u.index),
                    dv.name
                ));
            }
        }
    }
    let initial: Vec<usize> = ms
        .initial_unknowns
        .iter()
        .flat_map(|o| &o.unknown)
        .map(|u| u.index)
        .collect();
    for &i in &outputs {
        let v = &vars[i - 1];
        let init = v.initial.as_deref().unwrap_or("calculated");
        if init != "exact" && !initial.contains(&i) {
            fail(format!(
                "output `{}` has initial={init:?} but is not in ModelStructure/InitialUnknowns",
                v.name
            ));
        }
    }
    for u in ms.initial_unknowns.iter().flat_map(|o| &o.unknown) {
        for d in deps(u) {
            let dv = &vars[name_index(vars, name_at(d))];
            let exact = dv.causality == "input"
                || dv.initial.as_deref() == Some("exact")
                || (dv.causality == "parameter" && dv.initial.is_none());
            if !exact {
                fail(format!(
                    "ModelStructure/InitialUnknowns: `{}` depends on `{}`, which is neither an \
                     input nor a variable with initial=\"exact\"",
                    name_at(u.index),
                    dv.name
                ));
            }
        }
    }
}

fn name_index(vars: &[Sv], name: &str) -> usize {
    vars.iter().position(|v| v.name == name).unwrap()
}

fn rust_ident(name: &str) -> String {
    name.to_uppercase()
}

fn enum_variant(kind: &str, value: &str) -> String {
    let mut c = value.chars();
    let first = c.next().map(|f| f.to_ascii_uppercase()).unwrap_or_default();
    format!("{kind}::{first}{}", c.as_str())
}

fn generate(md: &Md) -> String {
    let vars = &md.model_variables.scalar_variable;
    let mut code = String::new();
    let mut slots: BTreeMap<&str, usize> = BTreeMap::new();
    let mut by_vr: BTreeMap<&str, Vec<u16>> = BTreeMap::new();
    let mut specs = String::new();
    let mut consts: BTreeMap<&str, String> = BTreeMap::new();
    for (pos, sv) in vars.iter().enumerate() {
        let (ty, attrs) = type_of(sv);
        let slot = slots.entry(ty).or_insert(0);
        let table = by_vr.entry(ty).or_default();
        let vr = sv.value_reference as usize;
        if table.len() <= vr {
            table.resize(vr + 1, u16::MAX);
        }
        table[vr] = pos as u16;
        let initial = match (&sv.initial, sv.causality.as_str()) {
            (Some(i), _) => i.clone(),
            (None, "output" | "local" | "calculatedParameter") => "calculated".into(),
            (None, _) => "exact".into(),
        };
        let opt_f64 = |s: &Option<String>| match s {
            Some(s) => format!("Some({:?})", s.parse::<f64>().unwrap()),
            None => "None".into(),
        };
        let _ = writeln!(
            specs,
            "    VarSpec {{ name: {:?}, value_reference: {}, ty: VarType::{ty}, causality: {}, \
             variability: {}, initial: {}, start: {}, min: {}, max: {}, unit: {}, slot: {} }},",
            sv.name,
            sv.value_reference,
            enum_variant("Causality", &sv.causality),
            enum_variant("Variability", &sv.variability),
            enum_variant("Initial", &initial),
            attrs
                .start
                .as_ref()
                .map(|s| format!("Some({})", parse_start(&sv.name, ty, s)))
                .unwrap_or_else(|| "None".into()),
            opt_f64(&attrs.min),
            opt_f64(&attrs.max),
            attrs
                .unit
                .as_ref()
                .map(|u| format!("Some({u:?})"))
                .unwrap_or_else(|| "None".into()),
            slot
        );
        let _ = writeln!(
            consts.entry(ty).or_default(),
            "    /// `{}` (value reference {}).\n    pub const {}: usize = {};",
            sv.name,
            sv.value_reference,
            rust_ident(&sv.name),
            slot
        );
        *slot += 1;
    }
    let cats: Vec<String> = md
        .log_categories
        .iter()
        .flat_map(|c| &c.category)
        .map(|c| format!("{:?}", c.name))
        .collect();
    let table = |ty: &str| {
        let t = by_vr.get(ty).cloned().unwrap_or_default();
        format!("&{t:?}")
    };
    let _ = writeln!(
        code,
        "// Generated by build.rs from {XML_PATH}. Do not edit.\n\
         /// The variable table of `{XML_PATH}`.\n\
         pub static MODEL_INFO: ModelInfo = ModelInfo {{\n    model_name: {:?},\n    \
         model_identifier: {:?},\n    guid: {:?},\n    log_categories: &[{}],\n    \
         variables: &VARIABLES,\n    real_by_vr: {},\n    boolean_by_vr: {},\n    \
         n_real: {},\n    n_boolean: {},\n}};\n",
        md.model_name,
        md.co_simulation.model_identifier,
        md.guid,
        cats.join(", "),
        table("Real"),
        table("Boolean"),
        slots.get("Real").copied().unwrap_or(0),
        slots.get("Boolean").copied().unwrap_or(0),
    );
    let _ = writeln!(
        code,
        "static VARIABLES: [VarSpec; {}] = [\n{specs}];\n",
        vars.len()
    );
    for (ty, module) in [("Real", "real"), ("Boolean", "boolean")] {
        let _ = writeln!(
            code,
            "/// Slots of the {ty} variables in the {ty} storage array.\npub mod {module} {{\n{}}}\n",
            consts.get(ty).cloned().unwrap_or_default()
        );
    }
    code
}
