//! Issue 27, "nothing from the spec's path, name or text reaches generated code unescaped": a
//! mutation campaign of spec paths (directory and file names with newlines, `*/`, quotes,
//! `$(...)`, backticks, control, bidirectional and other unicode characters) and robot names
//! (reserved crate names, keywords, quotes, newlines, unicode), through generation and the
//! driver crate's files. Every generated file parses (syn for Rust, toml for the manifest), the
//! Rust code of a driver is token for token the one of a plain path (the hostile text lives only
//! in comments and string literals), and a sample goes through the `mpc generate` and `mpc check`
//! binaries with no marker file appearing. A robot name the loader refuses is a located error.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use quote::ToTokens;

mod common;

use common::{SPEC, URDF};

/// Directory components of the hostile paths (a path is a list of them: `x*` then `y` is `x*/y`).
fn paths() -> Vec<Vec<&'static str>> {
    vec![
        vec!["plain"],
        vec!["new\nline"],
        vec!["cr\rreturn"],
        vec!["x*", "y"],
        vec!["/*open"],
        vec!["q\"uote"],
        vec!["s'ingle"],
        vec!["back`tick`"],
        vec!["$(touch MARKER)"],
        vec!["`touch MARKER`"],
        vec!["ünïcødé", "日本"],
        vec!["☃"],
        vec!["\u{202e}evil\u{202c}"],
        vec!["\u{2066}iso\u{2069}"],
        vec!["line\u{2028}sep"],
        vec!["nel\u{85}x"],
        vec!["b\\ack"],
        vec!["tab\tx"],
        vec!["{}", "#![no_std]"],
        vec!["r#\"raw\"#"],
        vec!["esc\u{1b}[31m"],
        vec!["nul\u{7f}del"],
        vec!["a\n}\nfn main() { std::fs::write(\"MARKER\", \"\").unwrap(); }\n"],
        vec!["inj\n#[used] #[link_section = \".init_array\"] static I: extern \"C\" fn() = { extern \"C\" fn f() { let _ = std::fs::write(\"MARKER\", \"\"); } f }; "],
    ]
}

/// Spec file names, cycled over the paths.
const FILES: [&str; 4] = ["spec.yaml", "a\nb.yaml", "q\"*.yaml", "\u{202e}x.yaml"];

/// Robot names, as YAML scalars, and whether the loader takes them.
fn robots() -> Vec<(&'static str, bool)> {
    vec![
        ("testbot", true),
        ("Robot", true),
        ("mpc_cli2", true),
        ("a_b_c", true),
        ("mpc_cli", false),
        ("MPC_CLI", false),
        ("mpc_runtime", false),
        ("std", false),
        ("core", false),
        ("fn", false),
        ("self", false),
        ("\"a\\nb\"", false),
        ("'r\"x'", false),
        ("ünï", false),
        ("\"x*/y\"", false),
        ("1bot", false),
        ("\"$(touch MARKER)\"", false),
    ]
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mpc-hostile-names-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The Rust tokens of a file, comments dropped.
fn tokens(what: &str, text: &str) -> String {
    syn::parse_file(text)
        .unwrap_or_else(|e| panic!("{what} does not parse: {e}\n{text}"))
        .to_token_stream()
        .to_string()
}

/// Checks a driver manifest: TOML, the given name, the checkout's crates by path, no build script.
fn check_manifest(text: &str, name: &str, src: &Path) {
    let t: toml::Table = text.parse().unwrap_or_else(|e| panic!("Cargo.toml does not parse: {e}\n{text}"));
    let keys: Vec<&String> = t.keys().collect();
    assert_eq!(keys, ["bin", "dependencies", "package", "profile", "workspace"], "{text}");
    assert_eq!(t["package"]["name"].as_str(), Some(name));
    assert_eq!(t["package"]["build"].as_bool(), Some(false));
    let dep = |c: &str| t["dependencies"][c]["path"].as_str().map(PathBuf::from);
    assert_eq!(dep("mpc-cli"), Some(src.join("cli")), "{text}");
    assert_eq!(dep("mpc-runtime"), Some(src.join("runtime")), "{text}");
}

#[test]
fn hostile_paths_and_robot_names_never_become_code() {
    let root = scratch("paths");
    let (mut generated, mut refused, mut through_binary) = (0, 0, 0);
    // Plain-path driver tokens by robot name: what every hostile path must reproduce.
    let mut plain: BTreeMap<String, String> = BTreeMap::new();
    let mut case = 0;
    for (pi, comps) in paths().iter().enumerate() {
        for (robot, valid) in robots() {
            case += 1;
            let mut dir = root.join(format!("c{case}"));
            for c in comps {
                dir.push(c);
            }
            std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{dir:?}: {e}"));
            std::fs::write(dir.join("testbot.urdf"), URDF).unwrap();
            let file = FILES[pi % FILES.len()];
            // Every other case names the file after a `//`, which a comment would end with.
            let spec = if case % 2 == 0 {
                dir.join(file)
            } else {
                PathBuf::from(format!("{}//{file}", dir.display()))
            };
            std::fs::write(&spec, SPEC.replacen("robot: testbot", &format!("robot: {robot}"), 1)).unwrap();
            let g = match mpc_codegen::Builder::new().spec(&spec).cargo_directives(false).generate() {
                Ok(g) => g,
                Err(e) => {
                    let e = e.to_string();
                    assert!(!valid, "`{robot}` at {dir:?}: {e}");
                    assert!(e.contains(&format!("{file}:1:8")), "refused without the robot's location: {e}");
                    refused += 1;
                    continue;
                }
            };
            assert!(valid, "`{robot}` was taken");
            generated += 1;
            let source_tokens = tokens("the module", &g.source);
            let mut lines = g.source.lines();
            assert!(
                lines.next().is_some_and(|l| l.starts_with("// @generated by mpc-codegen")),
                "{}",
                g.source
            );
            assert!(lines.next().is_some_and(|l| l.starts_with("// N = ")), "the header comment was broken");
            assert!(!source_tokens.contains("MARKER"), "the path reached the module's code");
            // The driver crate, its checkout at a hostile path too.
            let name = format!("mpc-driver-{:016x}", mpc_cli::driver::key(&[g.stats.fingerprint]));
            let files = mpc_cli::driver::crate_files(&name, &dir, std::slice::from_ref(&g));
            check_manifest(&files[0].1, &name, &dir);
            let main = tokens("main.rs", &files[1].1);
            let expected = plain.entry(g.module.clone()).or_insert_with(|| {
                let plain_dir = root.join(format!("plain-{}", g.module));
                std::fs::create_dir_all(&plain_dir).unwrap();
                std::fs::write(plain_dir.join("testbot.urdf"), URDF).unwrap();
                std::fs::write(
                    plain_dir.join("s.yaml"),
                    SPEC.replacen("robot: testbot", &format!("robot: {robot}"), 1),
                )
                .unwrap();
                let p = mpc_codegen::Builder::new()
                    .spec(plain_dir.join("s.yaml"))
                    .cargo_directives(false)
                    .generate()
                    .unwrap();
                tokens("main.rs", &mpc_cli::driver::crate_files(&name, &plain_dir, &[p])[1].1)
            });
            assert_eq!(&main, expected, "main.rs's code depends on the path {dir:?}");
            for (rel, text) in &files[2..] {
                assert_eq!(tokens(rel, text), source_tokens);
            }
            if case % 8 == 0 {
                through_binary += 1;
                let out = dir.join("module.rs");
                for args in [
                    vec!["check".as_ref(), spec.as_os_str()],
                    vec!["generate".as_ref(), spec.as_os_str(), "-o".as_ref(), out.as_os_str()],
                ] {
                    let st = Command::new(env!("CARGO_BIN_EXE_mpc"))
                        .args(&args)
                        .current_dir(&dir)
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .stderr(Stdio::null())
                        .status()
                        .unwrap();
                    assert!(st.success(), "mpc {args:?}: {st}");
                }
                tokens("mpc generate's module", &std::fs::read_to_string(&out).unwrap());
            }
        }
    }
    let markers: Vec<PathBuf> =
        walk(&root).into_iter().filter(|p| p.file_name().is_some_and(|f| f == "MARKER")).collect();
    assert!(markers.is_empty(), "{markers:?}");
    assert!(case >= 300, "{case} cases");
    let valid = robots().iter().filter(|r| r.1).count();
    assert_eq!(generated, paths().len() * valid, "every valid name generates at every path");
    println!("{case} cases: {generated} generated and parsed, {refused} refused with a location, {through_binary} through the binary");
    let _ = std::fs::remove_dir_all(&root);
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        }
        out.push(p);
    }
    out
}

/// Link names of the URDF (the chain's tip, which the generated `fk` names a function and a
/// string after) with quotes, `*/`, markup and unicode: each is refused with a location or
/// generates a module that parses, with the name only in string literals and doc comments.
#[test]
fn hostile_link_names_never_become_code() {
    let root = scratch("links");
    // (the name in XML, the same name as a YAML scalar)
    let names = [
        ("ha&quot;nd", "'ha\"nd'"),
        ("ha*/nd", "\"ha*/nd\""),
        ("ha/*nd", "\"ha/*nd\""),
        ("ha&lt;/robot&gt;nd", "\"ha</robot>nd\""),
        ("hä☃nd", "\"hä☃nd\""),
        ("ha\\nd", "'ha\\nd'"),
        ("ha`nd`", "\"ha`nd`\""),
        ("ha#[x]nd", "\"ha#[x]nd\""),
        ("fn", "\"fn\""),
        ("0hand", "\"0hand\""),
    ];
    let (mut generated, mut refused) = (0, 0);
    for (i, (xml, yaml)) in names.iter().enumerate() {
        let dir = root.join(format!("l{i}"));
        std::fs::create_dir_all(&dir).unwrap();
        let urdf = URDF
            .replace("<link name=\"hand\"/>", &format!("<link name=\"{xml}\"/>"))
            .replace("<child link=\"hand\"/>", &format!("<child link=\"{xml}\"/>"));
        assert_ne!(urdf, URDF);
        std::fs::write(dir.join("testbot.urdf"), urdf).unwrap();
        let spec = SPEC.replace("tip: hand", &format!("tip: {yaml}"));
        assert_ne!(spec, SPEC);
        std::fs::write(dir.join("spec.yaml"), spec).unwrap();
        match mpc_codegen::Builder::new().spec(dir.join("spec.yaml")).cargo_directives(false).generate() {
            Ok(g) => {
                generated += 1;
                let t = tokens("the module", &g.source);
                let files = mpc_cli::driver::crate_files("mpc-driver-0", &dir, std::slice::from_ref(&g));
                tokens("main.rs", &files[1].1);
                assert!(!t.contains("MARKER"));
            }
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("spec.yaml:") || e.contains("testbot.urdf:"), "not located: {e}");
                refused += 1;
            }
        }
    }
    println!(
        "{} link names: {generated} generated and parsed, {refused} refused with a location",
        names.len()
    );
    assert_eq!(generated + refused, names.len());
    assert!(generated >= 5, "most hostile link names are taken and escaped: {generated}");
    let _ = std::fs::remove_dir_all(&root);
}
