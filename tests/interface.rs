//! The golden snapshot of each FMU's interface: `tests/data/interface/<model>.txt` is the
//! interface its `modelDescription.xml` declares (names, value references, types, causality,
//! variability, initial, units, start, min, max, the continuous states and their derivatives,
//! the dependencies of ModelStructure), written as readable text. A change of an interface shows
//! in review as a change of that one file; `UPDATE_SNAPSHOTS=1 cargo test --test interface`
//! rewrites the files from the XMLs.
//!
//! The typed views the bindings read and write are generated from the same XMLs
//! (`fmi2_export::build`); a test here checks the body's views against the snapshot's roles.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fmi2_schema::{Causality, ModelDescription, ScalarVariable, Unknown};
use vehicle_body::vars;

/// Each FMU of the workspace: its model name and its model description, from the root.
const FMUS: [(&str, &str); 3] = [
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

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn snapshot_path(model: &str) -> PathBuf {
    root().join(format!("tests/data/interface/{model}.txt"))
}

fn parse(xml: &str) -> ModelDescription {
    let text = std::fs::read_to_string(root().join(xml)).expect("read the model description");
    ModelDescription::from_xml(&text).expect("parse the model description")
}

/// `-` for a value the XML does not give.
fn or_dash(x: Option<String>) -> String {
    x.unwrap_or_else(|| "-".into())
}

/// Is variable `i` (0-based) a continuous state: does a `derivative` attribute name it?
fn is_state(md: &ModelDescription, i: usize) -> bool {
    md.model_variables
        .iter()
        .any(|v| v.derivative() == Some(i as u32 + 1))
}

/// The names of the dependencies of `u`; `(all)` when the attribute is absent.
fn dependencies(md: &ModelDescription, u: &Unknown) -> String {
    let name = |i: usize| md.model_variables[i - 1].name.as_str();
    match &u.dependencies {
        None => "(all)".into(),
        Some(d) if d.is_empty() => "(none)".into(),
        Some(d) => {
            let kinds = u.dependencies_kind.as_deref().unwrap_or_default();
            d.iter()
                .enumerate()
                .map(|(k, &i)| match kinds.get(k) {
                    Some(kind) => format!("{} ({kind:?})", name(i)),
                    None => name(i).to_string(),
                })
                .collect::<Vec<_>>()
                .join(" ")
        }
    }
}

/// The interface of `md` as the snapshot writes it.
fn render(md: &ModelDescription, xml: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# The interface {xml} declares, checked by tests/interface.rs.\n\
         # Rewrite it with UPDATE_SNAPSHOTS=1 cargo test --test interface after changing the XML.\n"
    );
    let _ = writeln!(out, "model {}", md.model_name);
    let _ = writeln!(out, "guid {}", md.guid);
    if let Some(cs) = &md.co_simulation {
        let _ = writeln!(out, "CoSimulation {}", cs.model_identifier);
    }
    if let Some(me) = &md.model_exchange {
        let _ = writeln!(out, "ModelExchange {}", me.model_identifier);
    }
    let _ = writeln!(
        out,
        "event indicators {}\n",
        md.number_of_event_indicators.unwrap_or(0)
    );
    let header = [
        "name",
        "vr",
        "type",
        "causality",
        "variability",
        "initial",
        "unit",
        "start",
        "min",
        "max",
        "role",
    ];
    let rows: Vec<[String; 11]> = md
        .model_variables
        .iter()
        .enumerate()
        .map(|(i, v)| row(md, i, v))
        .collect();
    let widths: Vec<usize> = (0..header.len())
        .map(|c| {
            rows.iter()
                .map(|r| r[c].len())
                .chain([header[c].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[&str]| -> String {
        let padded: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect();
        padded.join("  ").trim_end().to_string() + "\n"
    };
    out.push_str(&line(&header));
    for r in &rows {
        out.push_str(&line(&r.iter().map(String::as_str).collect::<Vec<_>>()));
    }
    let ms = &md.model_structure;
    let name = |i: usize| md.model_variables[i - 1].name.as_str();
    let _ = writeln!(out, "\nOutputs (name: dependencies)");
    for u in &ms.outputs {
        let _ = writeln!(out, "  {}: {}", name(u.index), dependencies(md, u));
    }
    if !ms.derivatives.is_empty() {
        let _ = writeln!(
            out,
            "\nDerivatives (state, its derivative: the derivative's dependencies)"
        );
        for u in &ms.derivatives {
            let der = &md.model_variables[u.index - 1];
            let state = der
                .derivative()
                .map_or("?", |s| md.model_variables[s as usize - 1].name.as_str());
            let _ = writeln!(out, "  {state}, {}: {}", der.name, dependencies(md, u));
        }
    }
    let _ = writeln!(out, "\nInitialUnknowns (name: dependencies)");
    for u in &ms.initial_unknowns {
        let _ = writeln!(out, "  {}: {}", name(u.index), dependencies(md, u));
    }
    out
}

/// The typed view of the generated Rust a variable is in (`fmi2_export::build`'s roles).
fn role(md: &ModelDescription, i: usize, v: &ScalarVariable) -> &'static str {
    if is_state(md, i) {
        return "States";
    }
    match v.causality {
        Causality::Input => "Inputs",
        Causality::Parameter => "Parameters",
        Causality::CalculatedParameter => "CalculatedParameters",
        Causality::Output => "Outputs",
        Causality::Local => "Locals",
        _ => "-",
    }
}

fn row(md: &ModelDescription, i: usize, v: &ScalarVariable) -> [String; 11] {
    let ty = match v.declared_type() {
        Some(d) => format!("{}({d})", v.variable_type().name()),
        None => v.variable_type().name().to_string(),
    };
    [
        v.name.clone(),
        v.value_reference.to_string(),
        ty,
        v.causality.name().to_string(),
        v.variability.name().to_string(),
        or_dash(v.effective_initial().map(|i| i.name().to_string())),
        or_dash(md.unit_of(v).map(str::to_string)),
        or_dash(v.start().map(|s| s.to_string())),
        or_dash(v.min().map(|s| s.to_string())),
        or_dash(v.max().map(|s| s.to_string())),
        role(md, i, v).to_string(),
    ]
}

/// Each FMU's interface is its snapshot, line for line.
#[test]
fn each_interface_is_its_snapshot() {
    let update = std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v == "1");
    let mut stale = Vec::new();
    for (model, xml) in FMUS {
        let md = parse(xml);
        assert_eq!(md.model_name, model, "{xml}");
        let want = render(&md, xml);
        let path = snapshot_path(model);
        if update {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, &want).unwrap();
            continue;
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        if have != want {
            let first = have
                .lines()
                .zip(want.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(have.lines().count().min(want.lines().count()));
            stale.push(format!(
                "{}: the interface of {xml} differs from line {}:\n  snapshot: {}\n  xml:      {}",
                path.display(),
                first + 1,
                have.lines().nth(first).unwrap_or("(end)"),
                want.lines().nth(first).unwrap_or("(end)")
            ));
        }
    }
    assert!(
        stale.is_empty(),
        "{}\n\nIf the interface change is meant, rewrite the snapshots with\n  \
         UPDATE_SNAPSHOTS=1 cargo test --release --test interface\nand commit them with the XML.",
        stale.join("\n\n")
    );
}

/// The body's generated views hold the variables of the snapshot's roles, each once.
#[test]
fn the_generated_views_are_the_roles_of_the_xml() {
    let (_, xml) = FMUS[0];
    let md = parse(xml);
    let of_role = |want: &str| -> Vec<&str> {
        md.model_variables
            .iter()
            .enumerate()
            .filter(|(i, v)| role(&md, *i, v) == want)
            .map(|(_, v)| v.name.as_str())
            .collect()
    };
    assert_eq!(vars::Inputs::NAMES.to_vec(), of_role("Inputs"));
    assert_eq!(vars::Parameters::NAMES.to_vec(), of_role("Parameters"));
    assert_eq!(vars::States::NAMES.to_vec(), of_role("States"));
    assert_eq!(vars::Outputs::NAMES.to_vec(), of_role("Outputs"));
    let views = [
        &vars::Inputs::NAMES[..],
        &vars::Parameters::NAMES[..],
        &vars::States::NAMES[..],
        &vars::Outputs::NAMES[..],
    ]
    .concat();
    assert_eq!(views.len(), md.model_variables.len());
    // The value references of the views are those of the XML.
    for (names, vrs) in [
        (&vars::States::NAMES[..], &vars::States::REAL_VRS[..]),
        (&vars::Inputs::NAMES[..], &vars::Inputs::REAL_VRS[..]),
    ] {
        for (n, vr) in names.iter().zip(vrs) {
            let v = md.model_variables.iter().find(|v| v.name == *n).unwrap();
            assert_eq!(v.value_reference, *vr, "{n}");
        }
    }
}

/// The test can fail: a snapshot with one changed value reference is not the interface.
#[test]
fn a_changed_interface_is_not_its_snapshot() {
    let (_, xml) = FMUS[0];
    let mut md = parse(xml);
    let good = render(&md, xml);
    md.model_variables[0].value_reference += 1000;
    assert_ne!(render(&md, xml), good);
}
