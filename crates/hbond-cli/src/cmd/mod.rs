//! The commands of `hbond`, one module each, and what they share: the
//! error for the user with its exit code ([`Fail`]), standard output
//! ([`out`]), the scene of a command line ([`load`], [`scene_text`]), the
//! refusal of a key set twice ([`refuse_repeats`]) and the Ctrl-C flag
//! ([`interrupt_flag`]).
//!
//! - [`run`]: `hbond run` and `hbond resume`, which share one execution;
//! - [`sweep`]: `hbond sweep`;
//! - [`probe`]: `hbond probe`;
//! - [`plot`]: `hbond plot` (and the figures of `--plot`);
//! - [`print`]: the commands that print without running: `validate`,
//!   `example`, `schema`;
//! - [`cost`]: the cost of a run before it starts, and the refusal of a
//!   large one;
//! - [`progress`]: the progress bar, or lines in a log;
//! - [`summary`]: the texts of a run's summary and of a resume.

pub mod cost;
pub mod plot;
pub mod print;
pub mod probe;
pub mod progress;
pub mod run;
pub mod summary;
pub mod sweep;

use hbond_io::scene::{self, Scene};
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// An error for the user, with the exit code.
pub struct Fail(pub String, pub u8);

impl Fail {
    /// An error with exit code 2.
    pub fn new(msg: impl Into<String>) -> Self {
        Fail(msg.into(), 2)
    }
}

/// Write to standard output; a closed pipe (`hbond schema | head`) ends quietly.
pub fn out(text: &str) -> Result<(), Fail> {
    let mut o = std::io::stdout().lock();
    match o.write_all(text.as_bytes()).and_then(|_| o.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(Fail::new(format!("cannot write to standard output: {e}"))),
    }
}

/// The YAML text of a scene: a file, a built-in scene by name (a file of
/// that name takes precedence), or the built-in default.
pub fn scene_text(path: Option<&PathBuf>) -> Result<(String, String), Fail> {
    match path {
        Some(p) => scene::read_source(&p.to_string_lossy())
            .map(|(t, src)| (t, src.to_string()))
            .map_err(|e| Fail::new(e.message)),
        None => Ok((scene::BUILTIN[0].1.to_string(), "default scene".into())),
    }
}

/// The scene of `path` (as [`scene_text`]) with the `--set` overrides
/// `set`, each key given once.
pub fn load(path: Option<&PathBuf>, set: &[(String, String)]) -> Result<Scene, Fail> {
    let flags: Vec<(String, String)> = set
        .iter()
        .map(|(k, v)| (k.clone(), format!("--set {k}={v}")))
        .collect();
    refuse_repeats(
        &flags,
        "several values are a sweep: `hbond sweep --set KEY=V1,V2,...`",
    )?;
    let (text, origin) = scene_text(path)?;
    scene::from_str_with(&text, set).map_err(|e| Fail::new(format!("{origin}: {e}")))
}

/// Refuse two flags that set the same scene value (`stages[1].steps` and
/// `stages.1.steps` are one), which would otherwise keep the last
/// silently. `flags` holds each key and the text of its flag.
pub fn refuse_repeats(flags: &[(String, String)], hint: &str) -> Result<(), Fail> {
    for (i, (k, flag)) in flags.iter().enumerate() {
        let key = scene::canonical_path(k);
        if let Some((_, first)) = flags[..i]
            .iter()
            .find(|(k0, _)| scene::canonical_path(k0) == key)
        {
            return Err(Fail::new(format!(
                "`{key}` is set twice, by `{first}` and by `{flag}`; give it once ({hint})"
            )));
        }
    }
    Ok(())
}

/// A Ctrl-C flag: the first Ctrl-C sets it (the run stops after its current
/// step and writes what it computed); a second one exits at once.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let _ = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    flag
}
