//! `docs/layout.md`: the workspace's crates, from `cargo metadata`.

use crate::{Result, cell, header};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

pub fn render(root: &Path) -> Result<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let output = Command::new(cargo)
        .args([
            "metadata",
            "--no-deps",
            "--format-version",
            "1",
            "--offline",
        ])
        .arg("--manifest-path")
        .arg(root.join("Cargo.toml"))
        .output()
        .map_err(|e| format!("cannot run cargo metadata: {e}"))?;
    if !output.status.success() {
        return Err(format!(
            "cargo metadata failed: {}",
            String::from_utf8_lossy(&output.stderr)
        )
        .into());
    }
    let meta: Value = serde_json::from_slice(&output.stdout)?;
    let workspace_root = meta["workspace_root"].as_str().unwrap_or("");
    let packages = meta["packages"].as_array().cloned().unwrap_or_default();
    let names: Vec<&str> = packages.iter().filter_map(|p| p["name"].as_str()).collect();

    struct Crate {
        dir: String,
        name: String,
        description: String,
        targets: String,
        deps: String,
        dev_build: String,
    }
    let mut crates: Vec<Crate> = packages
        .iter()
        .map(|p| {
            let manifest = p["manifest_path"].as_str().unwrap_or("");
            let dir = Path::new(manifest)
                .parent()
                .and_then(|d| d.strip_prefix(workspace_root).ok())
                .map(|d| d.to_string_lossy().into_owned())
                .unwrap_or_default();
            let deps_of = |kinds: &[Option<&str>]| {
                let mut d: Vec<&str> = p["dependencies"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter(|d| kinds.contains(&d["kind"].as_str()))
                    .filter_map(|d| d["name"].as_str())
                    .filter(|n| names.contains(n))
                    .collect();
                d.sort();
                d.dedup();
                d
            };
            let normal = deps_of(&[None]);
            let list = |d: &[&str]| {
                d.iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let dev_build: Vec<&str> = deps_of(&[Some("dev"), Some("build")])
                .into_iter()
                .filter(|n| !normal.contains(n))
                .collect();
            let mut targets: Vec<String> = p["targets"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|t| {
                    let kinds: Vec<&str> = t["kind"]
                        .as_array()?
                        .iter()
                        .filter_map(Value::as_str)
                        .collect();
                    let name = t["name"].as_str()?;
                    let kind = kinds
                        .iter()
                        .find(|k| ["lib", "cdylib", "rlib", "bin", "proc-macro"].contains(k))?;
                    Some(match *kind {
                        "bin" => format!("bin `{name}`"),
                        _ => kinds
                            .iter()
                            .filter(|k| !matches!(**k, "bin" | "test" | "bench" | "example"))
                            .cloned()
                            .collect::<Vec<_>>()
                            .join("+"),
                    })
                })
                .collect();
            targets.sort();
            Crate {
                dir: if dir.is_empty() { ".".to_string() } else { dir },
                name: p["name"].as_str().unwrap_or("").to_string(),
                description: p["description"].as_str().unwrap_or("").to_string(),
                targets: targets.join(", "),
                deps: list(&normal),
                dev_build: list(&dev_build),
            }
        })
        .collect();
    crates.sort_by(|a, b| (a.dir != ".", &a.dir).cmp(&(b.dir != ".", &b.dir)));

    let mut out = String::new();
    header(
        &mut out,
        "The crates",
        "`cargo metadata` (each crate's `Cargo.toml`: its `description` and its dependencies)",
    );
    writeln!(
        out,
        "{} crates in one Cargo workspace. \"depends on\" lists the workspace crates a crate's \
         code uses; \"tests and build\" those only its tests, benchmarks or build script use. \
         [ARCHITECTURE.md](ARCHITECTURE.md) says how they fit together.",
        crates.len()
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "| crate | directory | targets | what it is | depends on | tests and build |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|")?;
    for c in &crates {
        writeln!(
            out,
            "| `{}` | [`{}`]({}) | {} | {} | {} | {} |",
            c.name,
            c.dir,
            if c.dir == "." {
                "..".to_string()
            } else {
                format!("../{}", c.dir)
            },
            c.targets,
            cell(&c.description),
            c.deps,
            c.dev_build
        )?;
    }
    Ok(out)
}
