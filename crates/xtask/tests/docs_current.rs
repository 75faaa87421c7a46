//! The generated documents of `docs/` are what the code says now.

use std::path::Path;

#[test]
fn generated_docs_are_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let stale: Vec<String> = xtask::docs(&root)
        .expect("the generator runs")
        .into_iter()
        .filter(|d| std::fs::read_to_string(root.join(&d.path)).ok().as_deref() != Some(&d.text))
        .map(|d| d.path.display().to_string())
        .collect();
    assert!(
        stale.is_empty(),
        "stale generated docs: {}; regenerate them with `{}` and commit the result",
        stale.join(", "),
        xtask::REGENERATE
    );
}
