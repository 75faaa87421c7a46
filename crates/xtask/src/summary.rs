//! `docs/summary-json.md`: the keys of `verify`'s summary.json, from its JSON Schema.

use crate::{Result, cell, code, header};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

const SCHEMA: &str = "crates/vehicle-verify/summary.schema.json";

/// One row: a key's path, its type, whether it is required, what it is.
struct Row {
    path: String,
    ty: String,
    required: bool,
    description: String,
}

pub fn render(root: &Path) -> Result<String> {
    let text = std::fs::read_to_string(root.join(SCHEMA))
        .map_err(|e| format!("cannot read {SCHEMA}: {e}"))?;
    let schema: Value = serde_json::from_str(&text).map_err(|e| format!("{SCHEMA}: {e}"))?;
    let mut rows = Vec::new();
    walk(&schema, &schema, "", &mut rows, 0);
    let mut out = String::new();
    header(&mut out, "summary.json", &format!("`{SCHEMA}`"));
    if let Some(d) = schema.get("description").and_then(Value::as_str) {
        writeln!(out, "{d}")?;
        writeln!(out)?;
    }
    let top = rows.iter().filter(|r| !r.path.contains(['.', '[']));
    writeln!(
        out,
        "`vehicle-body verify` writes it to `out/summary.json`; `validation/test_summary.py` checks \
         a real run against the schema. {} top-level keys. `<name>` stands for any key of a map \
         (a cycle's name, a parameter's), `[]` for the items of an array. A type left blank is \
         not constrained by the schema; the schema's conditional rules (`oneOf`, `if`) are in \
         the file itself.",
        top.count()
    )?;
    writeln!(out)?;
    writeln!(out, "| key | type | required | description |")?;
    writeln!(out, "|---|---|---|---|")?;
    for r in &rows {
        writeln!(
            out,
            "| {} | {} | {} | {} |",
            code(&r.path),
            cell(&r.ty),
            if r.required { "yes" } else { "" },
            cell(&r.description)
        )?;
    }
    Ok(out)
}

/// `#/$defs/name` resolved against the schema's root.
fn resolve<'a>(root: &'a Value, s: &'a Value) -> &'a Value {
    match s.get("$ref").and_then(Value::as_str) {
        Some(r) => r
            .strip_prefix("#/")
            .and_then(|p| p.split('/').try_fold(root, |v, k| v.get(k)))
            .map_or(s, |t| resolve(root, t)),
        None => s,
    }
}

/// The rows of the keys of object schema `s` at `prefix`, and of their members.
fn walk(root: &Value, s: &Value, prefix: &str, rows: &mut Vec<Row>, depth: usize) {
    let s = resolve(root, s);
    if depth > 8 {
        return;
    }
    let props = s.get("properties").and_then(Value::as_object);
    let required: Vec<&str> = s
        .get("required")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let extra = s.get("additionalProperties").filter(|a| a.is_object());
    // The required keys in the schema's order, then the optional ones (alphabetical).
    let mut keys: Vec<&str> = required.clone();
    if let Some(p) = props {
        keys.extend(
            p.keys()
                .map(String::as_str)
                .filter(|k| !required.contains(k)),
        );
    }
    for k in keys {
        let member = props.and_then(|p| p.get(k));
        // A key with no schema of its own takes the map's (`additionalProperties`) type.
        let ty_schema = member.filter(|m| has_type(root, m)).or(extra).or(member);
        let path = join(prefix, k);
        rows.push(Row {
            path: path.clone(),
            ty: ty_schema.map(|t| type_name(root, t)).unwrap_or_default(),
            required: required.contains(&k),
            description: member.map(|m| description(root, m)).unwrap_or_default(),
        });
        if let Some(m) = member {
            descend(root, m, &path, rows, depth);
        }
    }
    if let Some(a) = extra {
        let path = join(prefix, if props.is_some() { "<other>" } else { "<name>" });
        rows.push(Row {
            path: path.clone(),
            ty: type_name(root, a),
            required: false,
            description: description(root, a),
        });
        descend(root, a, &path, rows, depth);
    }
}

/// Into an object's keys, an array's items, or the object alternatives of a `oneOf`.
fn descend(root: &Value, m: &Value, path: &str, rows: &mut Vec<Row>, depth: usize) {
    let m = resolve(root, m);
    if m.get("properties").is_some()
        || m.get("required").is_some()
        || m.get("additionalProperties").is_some_and(Value::is_object)
    {
        walk(root, m, path, rows, depth + 1);
    } else if let Some(items) = m.get("items") {
        descend(root, items, &format!("{path}[]"), rows, depth + 1);
    } else if let Some(alts) = m.get("oneOf").and_then(Value::as_array) {
        for alt in alts {
            descend(root, alt, path, rows, depth + 1);
        }
    }
}

fn join(prefix: &str, k: &str) -> String {
    if prefix.is_empty() {
        k.to_string()
    } else {
        format!("{prefix}.{k}")
    }
}

fn has_type(root: &Value, s: &Value) -> bool {
    let s = resolve(root, s);
    ["type", "const", "enum", "oneOf"]
        .iter()
        .any(|k| s.get(k).is_some())
}

/// The schema's type in words: `number`, `string or null`, `"pass" or "fail"`, `const 1`.
fn type_name(root: &Value, s: &Value) -> String {
    let s = resolve(root, s);
    if let Some(c) = s.get("const") {
        return format!("const {c}");
    }
    if let Some(e) = s.get("enum").and_then(Value::as_array) {
        return e
            .iter()
            .map(Value::to_string)
            .collect::<Vec<_>>()
            .join(" or ");
    }
    match s.get("type") {
        None => {
            if let Some(alts) = s.get("oneOf").and_then(Value::as_array) {
                return alts
                    .iter()
                    .map(|a| type_name(root, a))
                    .collect::<Vec<_>>()
                    .join(" or ");
            }
            String::new()
        }
        Some(Value::String(t)) => match (t.as_str(), s.get("items")) {
            ("array", Some(items)) if has_type(root, items) => {
                format!("array of {}", type_name(root, items))
            }
            _ => t.clone(),
        },
        Some(Value::Array(ts)) => ts
            .iter()
            .filter_map(Value::as_str)
            .collect::<Vec<_>>()
            .join(" or "),
        Some(_) => String::new(),
    }
}

fn description(root: &Value, s: &Value) -> String {
    let own = s.get("description").and_then(Value::as_str);
    let resolved = resolve(root, s).get("description").and_then(Value::as_str);
    own.or(resolved).unwrap_or("").to_string()
}
