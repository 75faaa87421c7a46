//! `docs/cli.md`: the `vehicle-body` command's commands and options, from its clap definition.

use crate::{cell, code, header};
use clap::{Arg, ArgAction, Command};
use std::fmt::Write as _;

pub fn render() -> String {
    let mut root = vehicle_body_cli::command();
    root.build();
    let mut out = String::new();
    header(
        &mut out,
        "The `vehicle-body` command",
        "the clap definition in `crates/vehicle-body-cli/src/lib.rs`",
    );
    let about = root.get_about().map(|a| a.to_string()).unwrap_or_default();
    writeln!(
        out,
        "{about}. From the workspace, `cargo run --release -- COMMAND ...` runs it (the CLI is the \
         workspace's default member); every command takes `-h`/`--help`. Errors of usage or input \
         exit with status 2 and one `error:` line on stderr."
    )
    .unwrap();
    writeln!(out).unwrap();
    writeln!(out, "| command | what it does |").unwrap();
    writeln!(out, "|---|---|").unwrap();
    for sub in root.get_subcommands().filter(|s| shown(s)) {
        let name = sub.get_name();
        writeln!(
            out,
            "| [`{name}`](#{name}) | {} |",
            cell(&sub.get_about().map(|a| a.to_string()).unwrap_or_default())
        )
        .unwrap();
    }
    for sub in root.get_subcommands_mut().filter(|s| shown(s)) {
        let usage = sub.render_usage().to_string();
        command(&mut out, sub, &usage);
    }
    out
}

/// Every subcommand but clap's own `help`.
fn shown(s: &Command) -> bool {
    !s.is_hide_set() && s.get_name() != "help"
}

fn command(out: &mut String, sub: &Command, usage: &str) {
    writeln!(out).unwrap();
    writeln!(out, "## {}", sub.get_name()).unwrap();
    writeln!(out).unwrap();
    writeln!(out, "    {}", usage.trim_start_matches("Usage: ").trim()).unwrap();
    writeln!(out).unwrap();
    let about = sub
        .get_long_about()
        .or(sub.get_about())
        .map(|a| a.to_string())
        .unwrap_or_default();
    for p in about.split("\n\n") {
        writeln!(
            out,
            "{}",
            p.split_whitespace().collect::<Vec<_>>().join(" ")
        )
        .unwrap();
        writeln!(out).unwrap();
    }
    let args: Vec<&Arg> = sub
        .get_arguments()
        .filter(|a| !a.is_hide_set())
        .filter(|a| !matches!(a.get_action(), ArgAction::Help | ArgAction::Version))
        .collect();
    if args.is_empty() {
        return;
    }
    writeln!(out, "| argument | default | description |").unwrap();
    writeln!(out, "|---|---|---|").unwrap();
    for a in args {
        let flag = matches!(a.get_action(), ArgAction::SetTrue);
        let defaults: Vec<String> = a
            .get_default_values()
            .iter()
            .filter(|_| !flag)
            .map(|d| d.to_string_lossy().into_owned())
            .collect();
        let mut help = a
            .get_long_help()
            .or(a.get_help())
            .map(|h| h.to_string())
            .unwrap_or_default();
        if a.is_required_set() && !a.is_positional() {
            help.push_str(" (required)");
        }
        if matches!(a.get_action(), ArgAction::Append) && !help.contains("repeatable") {
            help.push_str(" (repeatable)");
        }
        let values: Vec<String> = a
            .get_possible_values()
            .iter()
            .filter(|v| !v.is_hide_set())
            .map(|v| match v.get_help() {
                Some(h) => format!("`{}`: {}", v.get_name(), h),
                None => format!("`{}`", v.get_name()),
            })
            .collect();
        if !values.is_empty() && !matches!(a.get_action(), ArgAction::SetTrue) {
            help.push_str("\n\nValues: ");
            help.push_str(&values.join("; "));
        }
        writeln!(
            out,
            "| {} | {} | {} |",
            code(&synopsis(a)),
            code(&defaults.join(",")),
            cell(&help)
        )
        .unwrap();
    }
    writeln!(out).unwrap();
}

/// `--set NAME=VALUE`, `-h`, `<SPEC>`.
fn synopsis(a: &Arg) -> String {
    let names: Vec<String> = a
        .get_value_names()
        .map(|v| v.iter().map(|n| n.to_string()).collect())
        .unwrap_or_else(|| vec![a.get_id().as_str().to_uppercase()]);
    let takes_value = !matches!(
        a.get_action(),
        ArgAction::SetTrue | ArgAction::SetFalse | ArgAction::Count
    );
    if a.is_positional() {
        return names
            .iter()
            .map(|n| format!("<{n}>"))
            .collect::<Vec<_>>()
            .join(" ");
    }
    let mut s = String::new();
    if let Some(c) = a.get_short() {
        write!(s, "-{c}").unwrap();
    }
    if let Some(l) = a.get_long() {
        if !s.is_empty() {
            s.push_str(", ");
        }
        write!(s, "--{l}").unwrap();
    }
    if takes_value {
        write!(s, " {}", names.join(" ")).unwrap();
    }
    s
}
