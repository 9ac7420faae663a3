//! Shared by the test modules of hbond-cli: the [`Sandbox`], a temporary
//! directory to run the `hbond` binary in, and readers of its output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// A fresh directory, and the binary run in it.
pub struct Sandbox {
    dir: tempfile::TempDir,
}

impl Sandbox {
    pub fn new() -> Self {
        Sandbox {
            dir: tempfile::tempdir().expect("a temporary directory"),
        }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Writes the file `name` in the sandbox; its path.
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// The binary with `args`, run in the sandbox, stdin closed.
    pub fn cmd(&self, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_hbond"));
        c.args(args).current_dir(self.path()).stdin(Stdio::null());
        c
    }

    /// Runs it to the end.
    pub fn run(&self, args: &[&str]) -> Output {
        self.cmd(args).output().expect("hbond runs")
    }

    /// Run and require exit code 0.
    pub fn ok(&self, args: &[&str]) -> Output {
        let out = self.run(args);
        assert!(
            out.status.success(),
            "hbond {args:?} failed ({:?})\nstdout:\n{}\nstderr:\n{}",
            out.status.code(),
            text(&out.stdout),
            text(&out.stderr)
        );
        out
    }

    /// The text of a file of the sandbox.
    pub fn read(&self, rel: &str) -> String {
        std::fs::read_to_string(self.path().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
    }
}

/// Output of the binary as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The header line of a CSV text.
pub fn header(csv: &str) -> &str {
    csv.lines().next().unwrap_or("")
}

/// Rows of a CSV text, checked to be complete: every row has the header's
/// number of fields.
pub fn rows(csv_text: &str) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_reader(csv_text.as_bytes());
    let n = r.headers().unwrap().len();
    r.records()
        .map(|x| {
            let x = x.expect("a well-formed CSV row");
            assert_eq!(
                x.len(),
                n,
                "a row with {} fields instead of {n}: {x:?}",
                x.len()
            );
            x
        })
        .collect()
}

/// The position of the column `name` in the files of row type `R`.
pub fn column<R: hbond_io::rows::Row>(name: &str) -> usize {
    R::COLUMNS
        .iter()
        .position(|c| *c == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {}", R::FILE))
}
