//! Build script: generates the built-in rigs (`rigs::openmanipulator_x`, `rigs::humanoid`)
//! from the rig files in `rigs/`, so that a rig's numbers live in its TOML file and nowhere
//! else. Each file becomes Rust source in `OUT_DIR` that the rig's module `include!`s:
//! `const` tables and `static`s built by core's `const fn` constructors, as a hand-written
//! rig would be, so a rig that core rejects still fails the build.
//!
//! The format is the host's rig-file format (`host/src/rig.rs`), read with the same
//! semantics: numbers are parsed as f64, angles converted to degrees in f64 and then cast
//! `as f32`, so the tables are bit for bit what the host's loader builds (its tests compare
//! the two). Only what a built-in rig needs is read, and anything this script does not
//! understand stops the build with the file and what is wrong rather than being skipped.
//!
//! The rig files live inside the package (`core/rigs/`) so that the published crate can
//! build; the workspace's top-level `rigs/` links to them.
//!
//! The work comes in three steps, a module each, with the types between them in a fourth:
//! [`schema`] is the file's shape as serde reads it, [`check`] turns it into a [`rig::Rig`]
//! in core's terms or says what is wrong, and [`emit`] writes that rig out as Rust source.
//! This file only finds the rig files and writes what the steps make of them.

mod check;
mod emit;
mod rig;
mod schema;

use std::path::{Path, PathBuf};
use std::{env, fs, process};

/// The rig files and the generated modules they become.
const RIGS: [(&str, &str); 2] = [
    ("openmanipulator-x.toml", "openmanipulator_x.rs"),
    ("humanoid.toml", "humanoid.rs"),
];

fn main() {
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets it"));
    for (file, module) in RIGS {
        let path = manifest.join("rigs").join(file);
        println!("cargo:rerun-if-changed={}", path.display());
        // Named as the crate sees it: the same file whichever `rigs/` it is reached through.
        let shown = format!("rigs/{file}");
        let code = fs::read_to_string(&path)
            .map_err(|e| format!("cannot read the rig file: {e}"))
            .and_then(|text| generate(&text, &shown));
        match code {
            Ok(code) => {
                if let Err(e) = fs::write(out.join(module), code) {
                    fail(&path, &format!("cannot write the generated module: {e}"));
                }
            }
            Err(message) => fail(&path, &message),
        }
    }
}

fn fail(path: &Path, message: &str) -> ! {
    eprintln!("error: {}: {message}", path.display());
    process::exit(1);
}

fn generate(text: &str, shown: &str) -> Result<String, String> {
    let file: schema::RigFile =
        toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())?;
    let rig = check::check(&file)?;
    Ok(emit::emit(&rig, shown))
}
