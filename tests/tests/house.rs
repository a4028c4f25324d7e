//! The house's size rules (issue 30, CONTRIBUTING.md), checked on the source of the six crates
//! `mpc-spec`, `mpc-codegen`, `mpc-runtime`, `mpc-generic`, `mpc-sim` and `mpc-cli` (their `src/`
//! trees):
//!
//! - no source file over [`MAX_FILE_LINES`] lines, counting the lines before its trailing
//!   `#[cfg(test)]` items (the unit tests);
//! - no function over [`MAX_FN_LINES`] lines: every `fn` and method (of an `impl` or a trait's
//!   default), from its `fn` line to its closing brace, outside `#[cfg(test)]` items. Each file
//!   is parsed with `syn`, and the lines are those of the spans.
//!
//! What still breaks a rule is on [`ALLOWED`], with its size today: the test fails if any of it
//! grows, or if anything else breaks a rule, and prints the list (and what no longer needs to be
//! on it) every run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use syn::{ImplItem, Item, TraitItem};

/// The most lines a source file may have before its unit tests.
const MAX_FILE_LINES: usize = 1000;
/// The most lines a function may have.
const MAX_FN_LINES: usize = 150;

/// The crates the rules cover, by directory.
const CRATES: &[&str] = &["mpc-spec", "codegen", "runtime", "generic", "sim", "cli"];

/// What breaks a rule today, with its size: `(file, None, lines before the unit tests)` for a
/// file, `(file, Some(function), lines)` for a function (`Type::method` for a method). Nothing
/// here may grow; each entry goes once its file or function is within the rules. The sizes are
/// those measured when this test was added (the same in the last commit and in the working
/// trees then being edited).
const ALLOWED: &[(&str, Option<&str>, usize)] = &[];

/// One rule broken: where, what, and how big.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Breach {
    file: String,
    function: Option<String>,
    lines: usize,
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.unwrap_or_else(|e| panic!("{}: {e}", dir.display())).path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
}

/// Whether the attributes hold `#[cfg(test)]`.
fn is_test(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| a.path().is_ident("cfg") && a.parse_args::<syn::Ident>().is_ok_and(|i| i == "test"))
}

/// The first line of an item, its attributes and doc comments included.
fn first_line(item: &Item) -> usize {
    use syn::spanned::Spanned;
    item.span().start().line
}

/// Lines from a function's `fn` line to its closing brace.
fn fn_lines(sig: &syn::Signature, block: &syn::Block) -> usize {
    let start = sig.fn_token.span.start().line;
    let end = block.brace_token.span.close().end().line;
    end + 1 - start
}

/// The name of an `impl`'s type (its last path segment), for the methods' names.
fn type_name(ty: &syn::Type) -> String {
    match ty {
        syn::Type::Path(p) => p.path.segments.last().map_or_else(|| "?".into(), |s| s.ident.to_string()),
        _ => "?".into(),
    }
}

/// Every function of `items` that is not a unit test, with its length.
fn functions(items: &[Item], out: &mut Vec<(String, usize)>) {
    for item in items {
        match item {
            Item::Fn(f) if !is_test(&f.attrs) => {
                out.push((f.sig.ident.to_string(), fn_lines(&f.sig, &f.block)))
            }
            Item::Impl(i) if !is_test(&i.attrs) => {
                let ty = type_name(&i.self_ty);
                for it in &i.items {
                    if let ImplItem::Fn(m) = it {
                        if !is_test(&m.attrs) {
                            out.push((format!("{ty}::{}", m.sig.ident), fn_lines(&m.sig, &m.block)));
                        }
                    }
                }
            }
            Item::Trait(t) if !is_test(&t.attrs) => {
                for it in &t.items {
                    if let TraitItem::Fn(m) = it {
                        if let Some(block) = &m.default {
                            out.push((format!("{}::{}", t.ident, m.sig.ident), fn_lines(&m.sig, block)));
                        }
                    }
                }
            }
            Item::Mod(m) if !is_test(&m.attrs) => {
                if let Some((_, inner)) = &m.content {
                    functions(inner, out);
                }
            }
            _ => {}
        }
    }
}

/// The lines of a file before its trailing `#[cfg(test)]` items, and its functions.
fn measure(path: &Path) -> (usize, Vec<(String, usize)>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let file = syn::parse_file(&text).unwrap_or_else(|e| panic!("{} does not parse: {e}", path.display()));
    let mut lines = text.lines().count();
    for item in file.items.iter().rev() {
        let attrs = match item {
            Item::Mod(m) => &m.attrs,
            Item::Fn(f) => &f.attrs,
            Item::Impl(i) => &i.attrs,
            Item::Use(u) => &u.attrs,
            Item::Const(c) => &c.attrs,
            Item::Static(s) => &s.attrs,
            Item::Struct(s) => &s.attrs,
            _ => break,
        };
        if !is_test(attrs) {
            break;
        }
        lines = first_line(item) - 1;
    }
    let mut fns = Vec::new();
    functions(&file.items, &mut fns);
    (lines, fns)
}

/// Every breach of the rules in the six crates.
fn breaches(root: &Path) -> Vec<Breach> {
    let mut out = Vec::new();
    for krate in CRATES {
        let mut files = Vec::new();
        rust_files(&root.join(krate).join("src"), &mut files);
        assert!(!files.is_empty(), "{krate}/src has no source file");
        for path in files {
            let file = path.strip_prefix(root).unwrap_or(&path).to_string_lossy().replace('\\', "/");
            let (lines, fns) = measure(&path);
            if lines > MAX_FILE_LINES {
                out.push(Breach { file: file.clone(), function: None, lines });
            }
            for (name, n) in fns {
                if n > MAX_FN_LINES {
                    out.push(Breach { file: file.clone(), function: Some(name), lines: n });
                }
            }
        }
    }
    out.sort();
    out
}

#[test]
fn no_file_over_1000_lines_and_no_function_over_150_outside_the_allowlist() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let found = breaches(&root);
    let allowed: BTreeMap<(&str, Option<&str>), usize> =
        ALLOWED.iter().map(|&(file, function, lines)| ((file, function), lines)).collect();
    assert_eq!(allowed.len(), ALLOWED.len(), "an entry is on the allowlist twice");
    let mut problems = Vec::new();
    println!(
        "house rules: files <= {MAX_FILE_LINES} lines (before the unit tests), functions <= {MAX_FN_LINES}"
    );
    println!("allowlist (what breaks a rule today; none of it may grow):");
    for &(file, function, limit) in ALLOWED {
        let now = found.iter().find(|b| b.file == file && b.function.as_deref() == function);
        let what = function.map_or_else(|| format!("{file} (file)"), |f| format!("{file}: fn {f}"));
        match now {
            Some(b) if b.lines > limit => {
                println!("  {what}: {} lines, allowed {limit}: GREW", b.lines);
                problems
                    .push(format!("{what} grew to {} lines (the allowlist holds it at {limit})", b.lines));
            }
            Some(b) => println!("  {what}: {} lines (allowed {limit})", b.lines),
            None => println!("  {what}: within the rules now (was {limit}): remove it from ALLOWED"),
        }
    }
    for b in &found {
        if !allowed.contains_key(&(b.file.as_str(), b.function.as_deref())) {
            let what = match &b.function {
                Some(f) => format!("{}: fn {f} is {} lines, more than {MAX_FN_LINES}", b.file, b.lines),
                None => format!("{} is {} lines, more than {MAX_FILE_LINES}", b.file, b.lines),
            };
            println!("  NOT ALLOWED: {what}");
            problems.push(what);
        }
    }
    assert!(
        problems.is_empty(),
        "{} breach(es) of the size rules (CONTRIBUTING.md): split the file or the function; the allowlist only shrinks:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

/// The measure itself: a file's unit tests are not counted, nor are their functions, and a
/// function's lines run from `fn` to its closing brace.
#[test]
fn the_measure_skips_unit_tests_and_counts_from_fn_to_brace() {
    let dir = std::env::temp_dir().join(format!("mpc-house-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join("sample.rs");
    let body = "    let x = 1;\n".repeat(200);
    let text = format!(
        "//! A module.\n\n/// Documented.\n#[inline]\npub fn short() -> u8 {{\n    1\n}}\n\nstruct S;\n\nimpl S {{\n    fn method(&self) {{\n{body}    }}\n}}\n\n#[cfg(test)]\nmod tests {{\n    #[test]\n    fn long() {{\n{body}    }}\n}}\n"
    );
    std::fs::write(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    let (lines, fns) = measure(&path);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(lines, 15 + 200, "lines before `#[cfg(test)] mod tests`");
    assert_eq!(fns, vec![("short".to_string(), 3), ("S::method".to_string(), 202)]);
}
