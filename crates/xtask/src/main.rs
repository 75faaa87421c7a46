//! `cargo xtask docs`: write the generated documents of `docs/` (see the library's docs).

use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().map(String::as_str).ne(["docs"]) {
        eprintln!(
            "usage: {}\n  writes docs/variables.md, docs/summary-json.md, docs/cli.md and docs/layout.md",
            xtask::REGENERATE
        );
        return ExitCode::from(2);
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let docs = match xtask::docs(&root) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for d in docs {
        let path = root.join(&d.path);
        let old = std::fs::read_to_string(&path).ok();
        if old.as_deref() == Some(d.text.as_str()) {
            println!("{}: current", d.path.display());
            continue;
        }
        if let Err(e) = std::fs::write(&path, &d.text) {
            eprintln!("error: cannot write {}: {e}", d.path.display());
            return ExitCode::from(2);
        }
        println!("{}: written", d.path.display());
    }
    ExitCode::SUCCESS
}
