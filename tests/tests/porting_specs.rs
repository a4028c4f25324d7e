//! Every spec of the porting guide (`docs/porting/*.yaml`) generates: `mpc-spec`'s
//! `tests/porting_doc.rs` checks that they load and that the guide shows and names them; a spec
//! that validates but that the generator cannot emit is caught here.

use std::path::{Path, PathBuf};

#[test]
fn every_porting_spec_generates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/porting");
    let mut specs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("docs/porting is readable")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    specs.sort();
    assert!(specs.len() >= 4, "docs/porting/ holds {} specs", specs.len());
    let mut failures = Vec::new();
    for spec in &specs {
        match mpc_codegen::Builder::new().spec(spec).cargo_directives(false).generate() {
            Ok(g) => {
                assert!(g.source.contains(&format!("pub struct {}", g.type_name)), "{}", spec.display());
                println!(
                    "{}: module `{}`, {} lines, {} graph nodes, {:.0} ms",
                    spec.display(),
                    g.module,
                    g.source.lines().count(),
                    g.graph_nodes,
                    (g.load_time + g.generate_time).as_secs_f64() * 1e3
                );
            }
            Err(e) => failures.push(format!("{} does not generate:\n{e}", spec.display())),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
