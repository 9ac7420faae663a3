//! The commands that print without running: `hbond validate` (the resolved
//! scene), `hbond example` (the built-in scenes) and `hbond schema` (every
//! scene key).

use super::{load, out, Fail};
use clap::Args;
use hbond_io::scene;
use hbond_io::schema;
use std::path::PathBuf;

/// The arguments of `hbond validate`.
#[derive(Args)]
pub struct ValidateArgs {
    /// The scene file (YAML) or a built-in scene's name. Omit it for the default scene.
    scene: Option<PathBuf>,
    /// Override a scalar of the scene by its dotted path.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scene::parse_assignment)]
    set: Vec<(String, String)>,
}

/// The arguments of `hbond example`.
#[derive(Args)]
pub struct ExampleArgs {
    /// The scene to print.
    name: Option<String>,
}

/// `hbond validate`: the scene, resolved, as YAML.
pub fn validate(a: ValidateArgs) -> Result<(), Fail> {
    load(a.scene.as_ref(), &a.set).and_then(|s| out(&s.to_yaml()))
}

/// `hbond schema`.
pub fn schema() -> Result<(), Fail> {
    out(&schema::render())
}

/// `hbond example`: the list of the built-in scenes, or one of them.
pub fn example(a: ExampleArgs) -> Result<(), Fail> {
    match a.name {
        None => {
            let mut t = String::new();
            for (n, text) in scene::BUILTIN {
                // The scene's opening comment, whole.
                let about: Vec<&str> = text
                    .lines()
                    .take_while(|l| l.starts_with('#'))
                    .map(|l| l.trim_start_matches('#').trim())
                    .collect();
                t.push_str(&format!("{n:24} {}\n", about.join(" ")));
            }
            out(&t)
        }
        Some(n) => match scene::builtin(&n) {
            Some(t) => out(t),
            None => {
                let names: Vec<&str> = scene::BUILTIN.iter().map(|(n, _)| *n).collect();
                let hint = scene::suggest(&n, names.iter().copied())
                    .map(|s| format!("; did you mean `{s}`?"))
                    .unwrap_or_default();
                Err(Fail::new(format!(
                    "no built-in scene `{n}`{hint} (available: {})",
                    names.join(", ")
                )))
            }
        },
    }
}
