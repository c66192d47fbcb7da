//! Build script: puts `memory.x` where cortex-m-rt's `link.x` looks for it (the linker
//! search path, via OUT_DIR), and makes cargo rebuild when it or the tick count changes.

use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x to OUT_DIR");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=ARMATURE_FW_TICKS");
    println!("cargo:rerun-if-env-changed=ARMATURE_FW_INTERP");
}
