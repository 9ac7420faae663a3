//! The built-in scenes (`hbond example`, `hbond run NAME`): their texts,
//! reading a scene by file name or built-in name, and the default scene.

use super::{from_str, suggest, Scene, SceneError};
use std::path::{Path, PathBuf};

/// The built-in scenes: `(name, YAML text)`. The first is the default.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "paper-biaxial-bonded",
        include_str!("../../scenes/paper-biaxial-bonded.yaml"),
    ),
    (
        "paper-biaxial-unbonded",
        include_str!("../../scenes/paper-biaxial-unbonded.yaml"),
    ),
    (
        "proportional",
        include_str!("../../scenes/proportional.yaml"),
    ),
    ("general", include_str!("../../scenes/general.yaml")),
];

/// Where a scene's text came from, for error messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    /// A file.
    File(PathBuf),
    /// A built-in scene, by name.
    Builtin(&'static str),
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::File(p) => write!(f, "{}", p.display()),
            Source::Builtin(n) => write!(f, "built-in scene `{n}`"),
        }
    }
}

/// The text of the scene named by `arg`: a file of that name, or else the
/// built-in scene of that name (a file takes precedence).
pub fn read_source(arg: &str) -> Result<(String, Source), SceneError> {
    let path = Path::new(arg);
    if path.exists() {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::plain("", format!("cannot read {arg}: {e}")))?;
        return Ok((text, Source::File(path.to_path_buf())));
    }
    if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == arg) {
        return Ok((text.to_string(), Source::Builtin(name)));
    }
    let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
    let hint = suggest(arg, names.iter().copied())
        .map(|s| format!("; did you mean `{s}`?"))
        .unwrap_or_default();
    Err(SceneError::plain(
        "",
        format!(
            "cannot read {arg}: no such file, and no built-in scene of that name{hint} (built-in: {})",
            names.join(", ")
        ),
    ))
}

/// The built-in scene called `name`.
pub fn builtin(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The default scene: the paper's bonded biaxial test.
pub fn default_scene() -> Scene {
    from_str(BUILTIN[0].1).expect("the built-in default scene is valid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::from_path;

    #[test]
    fn builtins_parse() {
        for (name, text) in BUILTIN {
            let s = from_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(&s.name, name);
        }
    }

    /// The built-in paper scenes and their copies in `examples/paper/` are
    /// one scene: they resolve to the same material, fabric, numerics and
    /// stages (their names and output settings may differ).
    #[test]
    fn builtin_paper_scenes_equal_their_examples() {
        for (builtin_name, file) in [
            ("paper-biaxial-bonded", "biaxial-bonded.yaml"),
            ("paper-biaxial-unbonded", "biaxial-unbonded.yaml"),
        ] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/paper")
                .join(file);
            let a = from_str(builtin(builtin_name).unwrap()).unwrap();
            let b = from_path(&path, &[]).unwrap();
            assert_eq!(
                (&a.material, &a.fabric, &a.numerics, &a.stages),
                (&b.material, &b.fabric, &b.numerics, &b.stages),
                "{builtin_name} differs from examples/paper/{file}"
            );
        }
    }
}
