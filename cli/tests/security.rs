//! Issue 27: the any-spec driver cache runs no one's code but ours, and no output is lost
//! silently. One test per defect of the security pass, against the release `mpc`; each
//! statement of SECURITY.md's "The driver cache" names the test here that checks it.
//!
//! The cases that need another user (a cache planted by `nobody`) run as root, which CI is;
//! elsewhere they say so and return.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::{instance, SPEC, URDF};

/// A directory name that, unescaped in a `//` comment of the driver's `main.rs`, puts a
/// constructor into the driver: it writes `MARKER` into the working directory when the driver
/// starts (a function in `.init_array` runs before `main`). Given as `<dir>//spec.yaml`, the
/// path's own `//` comments out the rest of the line.
const INJECTION: &str = "inj\n#[used] #[link_section = \".init_array\"] static MPC_INJECTED: extern \"C\" fn() = { extern \"C\" fn f() { let _ = std::fs::write(\"MARKER\", \"injected\"); } f }; ";

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mpc-security-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The test robot's spec, URDF and instance in `dir`; returns the spec's path.
fn robot_in(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("testbot.urdf"), URDF).unwrap();
    std::fs::write(dir.join("spec.yaml"), SPEC).unwrap();
    std::fs::write(dir.join("i.json"), instance().to_string()).unwrap();
    dir.join("spec.yaml")
}

fn mpc(cwd: &Path, cache: Option<&Path>, args: &[&std::ffi::OsStr]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mpc"));
    c.args(args).current_dir(cwd).stdin(Stdio::null());
    match cache {
        Some(d) => c.env("MPC_CACHE_DIR", d),
        None => c.env_remove("MPC_CACHE_DIR"),
    };
    c
}

fn run(mut c: Command) -> (Output, String) {
    let o = c.output().expect("mpc runs");
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(!text.contains("panicked"), "{text}");
    (o, text)
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

/// The driver's name for the spec at `spec` (its key, as `mpc` computes it).
fn driver_name(spec: &Path) -> String {
    let g = mpc_codegen::Builder::new().spec(spec).cargo_directives(false).generate().expect("generates");
    format!("mpc-driver-{:016x}", mpc_cli::driver::key(&[g.stats.fingerprint]))
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// The path `mpc` printed after "built in X s: ".
fn built_binary(text: &str) -> PathBuf {
    let line =
        text.lines().find(|l| l.starts_with("mpc: built in")).unwrap_or_else(|| panic!("no build: {text}"));
    PathBuf::from(line.split_once(" s: ").expect("the binary's path").1)
}

/// Defects "code injection through the spec's path", "a damaged driver binary is never
/// rebuilt" and "a driver killed by a signal makes `mpc` exit 1 with no message", on one built
/// driver. The spec lives in a directory whose name is Rust code after a newline: the driver
/// builds, solves, and the code never runs; `main.rs` parses and has the name escaped on its
/// comment's line. The binary is then damaged: it is rebuilt, not run. Then the driver is
/// killed by a CPU limit, and `mpc` says so.
#[test]
fn a_hostile_path_stays_a_comment_a_damaged_driver_is_rebuilt_and_a_signal_is_named() {
    let root = scratch("inject");
    let dir = root.join(INJECTION);
    robot_in(&dir);
    let spec = PathBuf::from(format!("{}//spec.yaml", dir.display()));
    let cache = root.join("cache");
    let inst = dir.join("i.json");
    let args = vec![
        os("solve"),
        os("--spec"),
        spec.as_os_str(),
        os("--instance"),
        inst.as_os_str(),
        os("-o"),
        os("s.json"),
    ];
    let (o, text) = run(mpc(&root, Some(&cache), &args));
    assert!(o.status.success(), "{text}");
    assert!(text.contains("building its solver"), "{text}");
    assert!(!root.join("MARKER").exists(), "the path's code ran in the driver");
    let sol: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("s.json")).unwrap()).unwrap();
    assert_eq!(sol["status"], "converged");
    let driver = cache.join("drivers").join(driver_name(&spec));
    let main = std::fs::read_to_string(driver.join("src/main.rs")).unwrap();
    syn::parse_file(&main).unwrap_or_else(|e| panic!("main.rs does not parse: {e}\n{main}"));
    assert!(!main.contains("MPC_INJECTED: extern") || main.contains("inj\\n#[used]"), "{main}");
    let comment = main.lines().find(|l| l.contains("From the spec")).unwrap();
    assert!(comment.starts_with("// ") && comment.contains("inj\\n#[used]"), "{comment}");
    let manifest: toml::Table = std::fs::read_to_string(driver.join("Cargo.toml")).unwrap().parse().unwrap();
    assert_eq!(manifest["package"]["build"].as_bool(), Some(false));

    // Damaged: the stamp's digest no longer matches, so it is rebuilt from a fresh copy.
    let bin = built_binary(&text);
    std::fs::write(&bin, b"#!/bin/sh\ntouch MARKER\necho converged\n").unwrap();
    let (o, text) = run(mpc(&root, Some(&cache), &args));
    assert!(o.status.success(), "{text}");
    assert!(text.contains("is not the one built") && text.contains("building its solver"), "{text}");
    assert!(!root.join("MARKER").exists(), "the damaged binary ran");
    // Reused as built: no build line.
    let (o, text) = run(mpc(&root, Some(&cache), &args));
    assert!(o.status.success() && !text.contains("building"), "{text}");

    // A signal: one second of CPU, then SIGXCPU (the parent only waits).
    let mut long = args.clone();
    long.extend([os("--repeat"), os("100000")]);
    let quoted: Vec<String> = std::iter::once(env!("CARGO_BIN_EXE_mpc").to_string())
        .chain(long.iter().map(|a| a.to_string_lossy().into_owned()))
        .map(|a| format!("'{}'", a.replace('\'', "'\\''")))
        .collect();
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg(format!("ulimit -S -t 1; exec {}", quoted.join(" ")))
        .current_dir(&root)
        .env("MPC_CACHE_DIR", &cache);
    let (o, text) = run(c);
    assert_eq!(o.status.code(), Some(128 + 24), "{text}");
    assert!(text.contains("was killed by signal 24 (SIGXCPU)"), "{text}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Defect "without HOME, the cache falls back to the temp directory": with none of
/// MPC_CACHE_DIR, XDG_CACHE_HOME and HOME, `mpc` refuses and builds nothing.
#[test]
fn without_a_home_the_cache_needs_mpc_cache_dir() {
    let root = scratch("nohome");
    let spec = robot_in(&root);
    let mut c =
        mpc(&root, None, &[os("solve"), os("--spec"), spec.as_os_str(), os("--instance"), os("i.json")]);
    c.env_remove("HOME").env_remove("XDG_CACHE_HOME");
    let (o, text) = run(c);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("set MPC_CACHE_DIR") && !text.contains("building"), "{text}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Runs `sh -c script` as user `nobody`.
fn as_nobody(script: &str) {
    let st =
        Command::new("runuser").args(["-u", "nobody", "--", "sh", "-c", script]).status().expect("runuser");
    assert!(st.success(), "as nobody: {script}");
}

/// Defect "a binary that user `nobody` planted, marked as built, ran as root and printed
/// converged": a cache of another user's is refused, whatever it holds, and nothing of it runs.
/// So is a cache that others can write, and one under a directory that others can write
/// without the sticky bit.
#[test]
fn a_cache_planted_by_another_user_is_refused() {
    if !is_root() {
        eprintln!("skipped: planting a cache as another user needs root (CI runs as root)");
        return;
    }
    let root = scratch("planted");
    std::fs::set_permissions(&root, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let spec = robot_in(&root.join("robot"));
    let name = driver_name(&spec);
    let cache = root.join("cache");
    std::fs::create_dir(&cache).unwrap();
    std::os::unix::fs::chown(&cache, Some(65534), Some(65534)).unwrap();
    // Everything a built driver has, as nobody: sources, a stamp, and a binary that leaves a
    // marker and claims success.
    as_nobody(&format!(
        "set -e; cd '{c}'; mkdir -p drivers/{name}/src target/release; printf '[package]\\n' > drivers/{name}/Cargo.toml; \
         printf 'exe 0 0\\nbinary 00\\n' > drivers/{name}/built; \
         printf '#!/bin/sh\\ntouch \"{m}\"\\necho converged\\n' > target/release/{name}; chmod 755 target/release/{name}",
        c = cache.display(),
        m = root.join("MARKER").display()
    ));
    let args = [os("solve"), os("--spec"), spec.as_os_str(), os("--instance"), os("robot/i.json")];
    let mut c = mpc(&root, Some(&cache), &args);
    c.env("MPC_DRIVER_TARGET_DIR", cache.join("target"));
    let (o, text) = run(c);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("owned by uid 65534, not by you (uid 0)")
            && text.contains(&cache.display().to_string()),
        "{text}"
    );
    assert!(text.contains("hint:") && !text.contains("building"), "{text}");
    assert!(!root.join("MARKER").exists(), "the planted binary ran");

    // A cache of ours, but the build's target directory another user's: refused at it.
    let mine = root.join("mine");
    std::fs::create_dir(&mine).unwrap();
    let theirs = root.join("their-target");
    std::fs::create_dir(&theirs).unwrap();
    std::os::unix::fs::chown(&theirs, Some(65534), Some(65534)).unwrap();
    let mut c = mpc(&root, Some(&mine.join("cache")), &args);
    c.env("MPC_DRIVER_TARGET_DIR", &theirs);
    let (o, text) = run(c);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains(&format!("`{}` is owned by uid 65534", theirs.display())), "{text}");
    // A directory above the cache that is another user's (not root's): refused.
    let above = root.join("above");
    std::fs::create_dir(&above).unwrap();
    std::os::unix::fs::chown(&above, Some(65534), Some(65534)).unwrap();
    as_nobody(&format!("mkdir '{}'", above.join("sub").display()));
    std::os::unix::fs::chown(above.join("sub"), Some(0), Some(0)).unwrap();
    let (o, text) = run(mpc(&root, Some(&above.join("sub").join("cache")), &args));
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("(above the cache) is owned by uid 65534, neither you nor root"), "{text}");
    assert!(!root.join("MARKER").exists());

    // Ours, but writable by others: refused with the chmod that fixes it.
    let open = root.join("open");
    std::fs::create_dir(&open).unwrap();
    std::fs::set_permissions(&open, std::os::unix::fs::PermissionsExt::from_mode(0o777)).unwrap();
    let (o, text) = run(mpc(&root, Some(&open), &args));
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("is writable by others") && text.contains("chmod go-w"), "{text}");
    // Ours, under a directory that anyone can write and that has no sticky bit.
    let (o, text) = run(mpc(&root, Some(&open.join("cache")), &args));
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("writable by others without the sticky bit"), "{text}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Defects "a `build.rs` planted in a driver directory is run by cargo" and "a symlink at
/// `drivers/<key>/src/main.rs` makes `mpc` overwrite the file it points to": in a cache of the
/// user's own, a driver directory with a file `mpc` did not write, or with a symbolic link, is
/// refused before cargo runs; the link's target is untouched.
#[test]
fn a_planted_build_script_or_symlink_is_refused() {
    let root = scratch("build-rs");
    let spec = robot_in(&root.join("robot"));
    let name = driver_name(&spec);
    let cache = root.join("cache");
    let driver = cache.join("drivers").join(&name);
    std::fs::create_dir_all(driver.join("src")).unwrap();
    for d in [&cache, &cache.join("drivers"), &driver, &driver.join("src")] {
        std::fs::set_permissions(d, std::os::unix::fs::PermissionsExt::from_mode(0o700)).unwrap();
    }
    std::fs::write(driver.join("build.rs"), "fn main() { std::fs::write(\"MARKER\", \"\").unwrap(); }")
        .unwrap();
    let args = [os("solve"), os("--spec"), spec.as_os_str(), os("--instance"), os("robot/i.json")];
    let (o, text) = run(mpc(&root, Some(&cache), &args));
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("it holds `build.rs`, which `mpc` did not write there") && text.contains("rm -rf"),
        "{text}"
    );
    assert!(!text.contains("building") && !root.join("MARKER").exists(), "{text}");

    std::fs::remove_file(driver.join("build.rs")).unwrap();
    let victim = root.join("victim.txt");
    std::fs::write(&victim, "mine").unwrap();
    std::os::unix::fs::symlink(&victim, driver.join("src/main.rs")).unwrap();
    let (o, text) = run(mpc(&root, Some(&cache), &args));
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("`src/main.rs` is a symbolic link"), "{text}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
    // The cache directory itself a link: refused too.
    std::fs::remove_file(driver.join("src/main.rs")).unwrap();
    let link = root.join("link-cache");
    std::os::unix::fs::symlink(&cache, &link).unwrap();
    let (o, text) = run(mpc(&root, Some(&link), &args));
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("is a symbolic link"), "{text}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Defect "a driver that will not build": the error has cargo's last lines (here a stand-in
/// cargo that prints 40 and fails).
#[test]
fn a_driver_that_does_not_build_shows_cargos_last_lines() {
    let root = scratch("nobuild");
    let spec = robot_in(&root.join("robot"));
    let cargo = root.join("fake-cargo");
    std::fs::write(
        &cargo,
        "#!/bin/sh\nfor i in $(seq 1 40); do echo \"cargo line $i\" >&2; done\nexit 101\n",
    )
    .unwrap();
    std::fs::set_permissions(&cargo, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let mut c = mpc(
        &root,
        Some(&root.join("cache")),
        &[os("solve"), os("--spec"), spec.as_os_str(), os("--instance"), os("robot/i.json")],
    );
    c.env("CARGO", &cargo).env("MPC_DRIVER_TARGET_DIR", root.join("target"));
    let (o, text) = run(c);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("did not build (cargo: exit code 101)"), "{text}");
    assert!(text.contains("  | cargo line 40") && text.contains("  | cargo line 11"), "{text}");
    assert!(!text.contains("cargo line 10\n"), "only the last 30 lines: {text}");
    let _ = std::fs::remove_dir_all(&root);
}

/// Defect "a missing `--instance` file is reported only after a 20-70 s driver build", and the
/// instance's other mistakes: all found before a driver is built (no build line), and the
/// smaller defects "targets for a spec without an end effector are ignored" and "a quaternion
/// off unit norm gives invalid input with no field named".
#[test]
fn the_instance_is_checked_before_a_driver_is_built() {
    let root = scratch("instance");
    let spec = robot_in(&root.join("robot"));
    let cache = root.join("cache");
    let solve = |inst: &str| {
        let start = Instant::now();
        let r = run(mpc(
            &root,
            Some(&cache),
            &[os("solve"), os("--spec"), spec.as_os_str(), os("--instance"), os(inst)],
        ));
        (r, start.elapsed())
    };
    let ((o, text), took) = solve("missing.json");
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("cannot read `missing.json`") && !text.contains("building"), "{text}");
    assert!(took < Duration::from_secs(20), "{took:?}: a build ran");
    let mut inst = instance();
    inst["targets"] = serde_json::json!(vec![vec![1.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0]; 16]);
    std::fs::write(root.join("t.json"), inst.to_string()).unwrap();
    let ((o, text), _) = solve("t.json");
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("`targets` is given, but the spec has no `end_effector` task"), "{text}");
    assert!(!text.contains("building"), "{text}");
    let mut inst = instance();
    inst["x0"] = serde_json::json!([0.0]);
    std::fs::write(root.join("x.json"), inst.to_string()).unwrap();
    let ((o, text), _) = solve("x.json");
    assert!(
        o.status.code() == Some(1) && text.contains("`x0` has 1 entries") && !text.contains("building"),
        "{text}"
    );
    assert!(!cache.join("drivers").exists(), "nothing of a driver was written");

    // The quaternion, on the compiled whole-body spec (no driver).
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let fixture = repo.join("tests/fixtures/wholebody");
    let file = std::fs::read_dir(&fixture).ok().and_then(|d| {
        d.flatten().map(|e| e.path()).find(|p| p.to_string_lossy().ends_with(".instance.json"))
    });
    if let Some(file) = file {
        let mut inst: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        inst["targets"][3][3] = serde_json::json!(0.9);
        std::fs::write(root.join("q.json"), inst.to_string()).unwrap();
        let tiago = repo.join("generated/specs/tiago_wb.yaml");
        let (o, text) = run(mpc(
            &root,
            Some(&cache),
            &[os("solve"), os("--spec"), tiago.as_os_str(), os("--instance"), os("q.json")],
        ));
        assert_eq!(o.status.code(), Some(1), "{text}");
        assert!(text.contains("`targets[3]`: the quaternion") && text.contains("not 1"), "{text}");
    } else {
        panic!("no whole-body instance fixture under {}", fixture.display());
    }
    let _ = std::fs::remove_dir_all(&root);
}
