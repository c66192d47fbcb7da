//! Build script: `memory.x` for cortex-m-rt's `link.x` (the M4F image's `build_memory.rs`),
//! rebuilt when it, the tick count or the interpolation mode changes.

#[path = "../firmware/build_memory.rs"]
mod build_memory;

fn main() {
    build_memory::link_memory_x(&["ARMATURE_FW_TICKS", "ARMATURE_FW_INTERP"]);
}
