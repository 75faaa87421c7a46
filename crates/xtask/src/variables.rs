//! `docs/variables.md`: each FMU's variables, from its `modelDescription.xml`.

use crate::{Result, cell, code, header};
use fmi2_schema::{ModelDescription, ScalarVariable, Value};
use std::fmt::Write as _;
use std::path::Path;

/// The model descriptions, as the FMUs ship them (paths from the workspace root).
const FMUS: &[(&str, &str)] = &[
    ("VehicleBody", "modelDescription/modelDescription.xml"),
    (
        "Driver",
        "crates/driver-fmu/modelDescription/modelDescription.xml",
    ),
    (
        "DriveCycle",
        "crates/drive-cycle-fmu/modelDescription/modelDescription.xml",
    ),
];

pub fn render(root: &Path) -> Result<String> {
    let mut out = String::new();
    let sources: Vec<String> = FMUS.iter().map(|(_, p)| format!("`{p}`")).collect();
    header(&mut out, "The FMUs' variables", &sources.join(", "));
    writeln!(
        out,
        "One table per FMU, in the order of its `ModelVariables`. `vr` is the value reference \
         (FMI 2.0 numbers them per type: a Real and an Integer may share one); min/max are the XML's (a finite input outside them is clipped, a parameter outside them \
         refused: see [c-api.md](c-api.md))."
    )?;
    for (name, rel) in FMUS {
        let xml = std::fs::read_to_string(root.join(rel))
            .map_err(|e| format!("cannot read {rel}: {e}"))?;
        let md = ModelDescription::from_xml(&xml).map_err(|e| format!("{rel}: {e}"))?;
        writeln!(out)?;
        writeln!(out, "## {name}")?;
        writeln!(out)?;
        let mut kinds = Vec::new();
        if md.co_simulation.is_some() {
            kinds.push("Co-Simulation");
        }
        if md.model_exchange.is_some() {
            kinds.push("Model Exchange");
        }
        writeln!(
            out,
            "`{rel}`: FMI {}, {}; {} variables.",
            md.fmi_version,
            kinds.join(" and "),
            md.model_variables.len()
        )?;
        if let Some(d) = &md.description {
            writeln!(out)?;
            writeln!(
                out,
                "> {}",
                d.split_whitespace().collect::<Vec<_>>().join(" ")
            )?;
        }
        writeln!(out)?;
        writeln!(
            out,
            "| name | vr | causality | variability | type | unit | start | min/max | description |"
        )?;
        writeln!(out, "|---|---:|---|---|---|---|---:|---|---|")?;
        for v in &md.model_variables {
            writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                code(&v.name),
                v.value_reference,
                v.causality.name(),
                v.variability.name(),
                type_of(&md, v),
                md.unit_of(v).map(code).unwrap_or_default(),
                v.start().map(|s| code(&value(&s))).unwrap_or_default(),
                range(v),
                cell(v.description.as_deref().unwrap_or("")),
            )?;
        }
    }
    Ok(out)
}

/// `Real`, with the declared type and, under Model Exchange, the state it is the derivative of.
fn type_of(md: &ModelDescription, v: &ScalarVariable) -> String {
    let mut t = v.variable_type().name().to_string();
    if let Some(d) = v.declared_type() {
        write!(t, " ({d})").unwrap();
    }
    if let Some(i) = v.derivative() {
        let state = md
            .model_variables
            .get(i as usize - 1)
            .map_or("?", |s| s.name.as_str());
        write!(t, ", d/dt of `{state}`").unwrap();
    }
    t
}

fn value(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        other => other.to_string(),
    }
}

fn range(v: &ScalarVariable) -> String {
    match (v.min(), v.max()) {
        (Some(a), Some(b)) => format!("{} .. {}", value(&a), value(&b)),
        (Some(a), None) => format!(">= {}", value(&a)),
        (None, Some(b)) => format!("<= {}", value(&b)),
        (None, None) => String::new(),
    }
}
