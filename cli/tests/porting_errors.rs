//! docs/porting.md, "When it goes wrong": every error the guide shows is the one `mpc` prints.
//!
//! A case is a `<!-- error: NAME[; FILE = BASE + fragment | FILE = block] -->` marker, then
//! (when the marker names a file) the fenced block that makes it, then a ```sh block of one `mpc`
//! command and a ```text block of what it prints. `FILE = BASE + fragment`: FILE is BASE (a spec
//! of docs/porting/) with each top-level section the ```yaml fragment gives replaced by the
//! fragment's (a section it does not have appended); `FILE = block`: the block is FILE. The
//! files are written into a copy of the repository's layout (`docs/porting/*.yaml`,
//! `generated/robots/<robot>/<robot>.urdf`) in a temporary directory outside the workspace; the
//! command runs from its `docs/porting/` with the built `mpc`, and its stderr must equal the
//! block but for the trailing newline, with nothing on stdout and exit code 1 (or 2, a flag's usage error). No case
//! may build a driver: the cache given to `mpc` must stay empty.

use std::path::{Path, PathBuf};
use std::process::Command;

const GUIDE: &str = include_str!("../../docs/porting.md");

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fenced block: its info string, its first line in the guide (1-based), its text.
struct Fence {
    info: String,
    line: usize,
    text: String,
}

/// One error case of the guide.
struct Case {
    name: String,
    line: usize,
    /// The file the case writes, and its text.
    file: Option<(String, String)>,
    command: String,
    expected: String,
}

/// The next fenced block from line `from` (0-based) on, past any prose; `None` at the next
/// marker or heading, or at the end of the guide.
fn next_fence(lines: &[&str], from: &mut usize) -> Option<Fence> {
    while *from < lines.len() {
        let l = lines[*from];
        if l.starts_with("<!-- error:") || l.starts_with("## ") || l.starts_with("### ") {
            return None;
        }
        if let Some(info) = l.strip_prefix("```") {
            let line = *from + 1;
            let mut text = String::new();
            *from += 1;
            while *from < lines.len() && lines[*from].trim_end() != "```" {
                text.push_str(lines[*from]);
                text.push('\n');
                *from += 1;
            }
            assert!(*from < lines.len(), "docs/porting.md:{line}: a fenced block is not closed");
            *from += 1;
            return Some(Fence { info: info.trim().to_string(), line, text });
        }
        *from += 1;
    }
    None
}

/// The next fenced block, which must be a ```want block of the case marked at `marker`.
fn expect_fence(lines: &[&str], i: &mut usize, want: &str, marker: usize) -> Fence {
    let f = next_fence(lines, i)
        .unwrap_or_else(|| panic!("docs/porting.md:{marker}: the error case has no ```{want} block"));
    assert!(
        f.info == want,
        "docs/porting.md:{}: expected the ```{want} block of the error case of line {marker}, found ```{}",
        f.line,
        f.info
    );
    f
}

/// Every case of the guide, in order; a marker not followed by its blocks panics, naming its line.
fn cases() -> Vec<Case> {
    let lines: Vec<&str> = GUIDE.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let Some(marker) = lines[i].strip_prefix("<!-- error:") else {
            i += 1;
            continue;
        };
        let line = i + 1;
        let at = |what: &str| format!("docs/porting.md:{line}: {what}");
        let marker =
            marker.strip_suffix("-->").unwrap_or_else(|| panic!("{}", at("the marker ends with -->")));
        let (name, file) = match marker.split_once(';') {
            Some((n, f)) => (n.trim().to_string(), Some(f.trim().to_string())),
            None => (marker.trim().to_string(), None),
        };
        i += 1;
        let file = file.map(|f| {
            let (target, source) =
                f.split_once('=').unwrap_or_else(|| panic!("{}", at("expected FILE = ...")));
            let (target, source) = (target.trim().to_string(), source.trim());
            let text = if source == "block" {
                let b =
                    next_fence(&lines, &mut i).unwrap_or_else(|| panic!("{}", at("no block for the file")));
                b.text
            } else {
                let base = source
                    .strip_suffix("+ fragment")
                    .unwrap_or_else(|| panic!("{}", at("expected `BASE + fragment` or `block`")))
                    .trim();
                let frag = expect_fence(&lines, &mut i, "yaml fragment", line);
                let base = std::fs::read_to_string(root().join("docs/porting").join(base))
                    .unwrap_or_else(|e| panic!("{}", at(&format!("docs/porting/{base}: {e}"))));
                merge(&base, &frag.text)
            };
            (target, text)
        });
        let command = expect_fence(&lines, &mut i, "sh", line).text;
        let command = command.trim().to_string();
        assert!(
            command.starts_with("mpc ") && !command.contains('\n'),
            "{}",
            at(&format!("the ```sh block is one `mpc` command, found {command:?}"))
        );
        let expected = expect_fence(&lines, &mut i, "text", line).text;
        out.push(Case { name, line, file, command, expected });
    }
    out
}

/// The top-level sections of a YAML text: (key, its lines). Lines before the first key, and
/// blank or comment lines at column 0 between sections, are sections of their own without a key.
fn sections(text: &str) -> Vec<(Option<String>, Vec<&str>)> {
    let mut out: Vec<(Option<String>, Vec<&str>)> = Vec::new();
    for l in text.lines() {
        let key = l
            .split_once(':')
            .map(|(k, _)| k)
            .filter(|k| !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
        let indented = l.starts_with(' ') || l.starts_with('-');
        match (key, out.last_mut()) {
            (Some(k), _) => out.push((Some(k.to_string()), vec![l])),
            (None, Some((Some(_), body))) if indented => body.push(l),
            (None, Some((None, body))) => body.push(l),
            (None, _) => out.push((None, vec![l])),
        }
    }
    out
}

/// `base` with each top-level section of `fragment` in place of its own (appended if new).
fn merge(base: &str, fragment: &str) -> String {
    let mut out = sections(base);
    for (key, body) in sections(fragment) {
        let Some(key) = key else { continue };
        match out.iter_mut().find(|(k, _)| k.as_deref() == Some(key.as_str())) {
            Some(slot) => slot.1 = body,
            None => out.push((Some(key), body)),
        }
    }
    let mut text: String = out.iter().flat_map(|(_, b)| b.iter()).map(|l| format!("{l}\n")).collect();
    if !text.ends_with('\n') {
        text.push('\n');
    }
    text
}

/// A fresh directory outside the workspace with `docs/porting/*.yaml` and the URDFs.
fn layout(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpc-porting-errors-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("docs/porting")).unwrap();
    for e in std::fs::read_dir(root().join("docs/porting")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "yaml") {
            std::fs::copy(&p, dir.join("docs/porting").join(p.file_name().unwrap())).unwrap();
        }
    }
    for e in std::fs::read_dir(root().join("generated/robots")).unwrap() {
        let robot = e.unwrap().path();
        let name = robot.file_name().unwrap().to_string_lossy().into_owned();
        let urdf = robot.join(format!("{name}.urdf"));
        if urdf.is_file() {
            std::fs::create_dir_all(dir.join("generated/robots").join(&name)).unwrap();
            std::fs::copy(&urdf, dir.join("generated/robots").join(&name).join(format!("{name}.urdf")))
                .unwrap();
        }
    }
    dir
}

#[test]
fn every_error_the_porting_guide_shows_is_the_one_mpc_prints() {
    let cases = cases();
    assert!(cases.len() >= 6, "docs/porting.md shows {} error cases, expected at least 6", cases.len());
    let mut failures = Vec::new();
    for case in &cases {
        let dir = layout(&case.name);
        let work = dir.join("docs/porting");
        let cache = dir.join("cache");
        std::fs::create_dir(&cache).unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(0o700)).unwrap();
        }
        if let Some((name, text)) = &case.file {
            std::fs::write(work.join(name), text).unwrap();
        }
        let args: Vec<&str> = case.command.split_whitespace().skip(1).collect();
        let o = Command::new(env!("CARGO_BIN_EXE_mpc"))
            .args(&args)
            .current_dir(&work)
            .env("MPC_CACHE_DIR", &cache)
            .env_remove("NO_COLOR")
            .output()
            .unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        let built = std::fs::read_dir(cache.join("drivers")).map(|d| d.count()).unwrap_or(0);
        let head = format!("docs/porting.md:{} (error `{}`): `{}`", case.line, case.name, case.command);
        if !matches!(o.status.code(), Some(1 | 2)) {
            failures.push(format!("{head} exits with {:?}, not 1 or 2; stderr:\n{stderr}", o.status.code()));
        } else if !stdout.is_empty() {
            failures.push(format!("{head} printed on stdout:\n{stdout}"));
        } else if stderr.trim_end_matches('\n') != case.expected.trim_end_matches('\n') {
            failures.push(format!(
                "{head} prints, on stderr:\n{stderr}\nwhere the guide shows:\n{}",
                case.expected
            ));
        } else if built != 0 {
            failures.push(format!("{head} built a driver: an error case must fail before any build"));
        } else {
            eprintln!("{head}: as shown (exit code {:?})", o.status.code());
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// The fragment rule of the guide: a section of the fragment replaces the base's section of the
/// same name and nothing else, a new one is appended, comments and blank lines between sections stay.
#[test]
fn a_fragment_replaces_its_sections_only() {
    let base = "# a spec\nrobot: r\njoints:\n  chain: { root: a, tip: b }\n  skip: [j]\n\ncost:\n  Q: { \"*\": 1.0 }\n";
    let merged = merge(base, "joints:\n  chain: { root: b, tip: a }\nsolver: { tolerance: 1.0e-6 }\n");
    assert_eq!(
        merged,
        "# a spec\nrobot: r\njoints:\n  chain: { root: b, tip: a }\n\ncost:\n  Q: { \"*\": 1.0 }\nsolver: { tolerance: 1.0e-6 }\n"
    );
}
