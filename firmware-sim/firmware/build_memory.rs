//! What both firmware build scripts do alike (this crate's `build.rs` and the Cortex-M0
//! image's, which includes this file by `#[path]`): put `memory.x` where cortex-m-rt's
//! `link.x` looks for it (the linker search path, via OUT_DIR), and tell cargo what reruns
//! the script. Once a script names one file to watch, cargo watches only what it names,
//! so this file names itself too.

use std::{env, fs, path::PathBuf};

/// Copies the package's `memory.x` to OUT_DIR and puts that on the linker's search path;
/// reruns on the memory map, the scripts, and the build-time switches in `env_vars` (which
/// rustc tracks for `option_env!` too; naming them makes it explicit).
pub fn link_memory_x(env_vars: &[&str]) {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x to OUT_DIR");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={}", file!());
    for var in env_vars {
        println!("cargo:rerun-if-env-changed={var}");
    }
}
