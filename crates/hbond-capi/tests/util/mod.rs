//! Shared helpers: the repository's paths, the staticlib, and compiling and
//! running C programs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The profile directory of this test binary (`target/release`): the test
/// executable is `target/<profile>/deps/tests-<hash>`.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable's path");
    exe.parent()
        .and_then(Path::parent)
        .expect("the test executable is in target/<profile>/deps")
        .to_path_buf()
}

/// `libhbond_capi.a`, built by cargo beside this test binary (the library
/// target is compiled with all its crate types for the tests). Of the copy
/// in `deps/` and the one `cargo build` puts in the profile directory, the
/// newer: an earlier `cargo build` leaves a stale one there.
pub fn staticlib() -> PathBuf {
    let dir = profile_dir();
    let modified = |p: &PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    [
        dir.join("deps/libhbond_capi.a"),
        dir.join("libhbond_capi.a"),
    ]
    .into_iter()
    .filter(|p| p.exists())
    .max_by_key(modified)
    .unwrap_or_else(|| {
        panic!(
            "libhbond_capi.a not found in {} (cargo builds it with the tests of hbond-capi)",
            dir.display()
        )
    })
}

/// A fresh directory under the profile directory for one test's files.
pub fn scratch(name: &str) -> PathBuf {
    let dir = profile_dir().join("hbond-capi-tests").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

/// Panic with the output of a command that failed.
pub fn check(what: &str, out: &Output) {
    assert!(
        out.status.success(),
        "{what} failed ({}):\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The system C compiler (`$CC`, else `cc`).
pub fn cc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".into())
}

/// How a C program is linked to the library.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Link {
    /// `libhbond_capi.a` and the system libraries it needs.
    Static,
    /// `-lhbond_capi`: `libhbond_capi.so`, found at run time by an rpath.
    Shared,
}

/// Compile `tests/c/<name>.c` with `flags` and link it to the library as
/// `link` says, into `dir`; the executable's path.
pub fn compile_c(name: &str, dir: &Path, flags: &[&str], link: Link) -> PathBuf {
    let src = root().join("tests/c").join(format!("{name}.c"));
    let exe = dir.join(name);
    let out = Command::new(cc())
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O1",
            "-g",
        ])
        // The reference is computed in Rust, which never contracts a*b+c
        // into an FMA: neither may the C program.
        .arg("-ffp-contract=off")
        .args(flags)
        .arg("-I")
        .arg(root().join("include"))
        .arg(&src)
        .args(match link {
            Link::Static => vec![staticlib().display().to_string()],
            Link::Shared => {
                let lib = staticlib()
                    .parent()
                    .expect("a directory")
                    .display()
                    .to_string();
                vec![
                    format!("-L{lib}"),
                    // DT_RPATH, searched before LD_LIBRARY_PATH (which cargo
                    // sets to the profile directory, where an earlier
                    // `cargo build` may have left an older library).
                    "-Wl,--disable-new-dtags".into(),
                    format!("-Wl,-rpath,{lib}"),
                    "-lhbond_capi".into(),
                ]
            }
        })
        .args(["-lpthread", "-ldl", "-lm"])
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("the system C compiler `cc` runs");
    check(&format!("compiling {}", src.display()), &out);
    exe
}
