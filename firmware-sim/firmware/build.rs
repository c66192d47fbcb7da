//! Build script: `memory.x` for cortex-m-rt's `link.x` (`build_memory.rs`, shared with the
//! Cortex-M0 image), rebuilt when it, the tick count, the interpolation mode or the reach
//! switch changes.

#[path = "build_memory.rs"]
mod build_memory;

fn main() {
    build_memory::link_memory_x(&[
        "ARMATURE_FW_TICKS",
        "ARMATURE_FW_INTERP",
        "ARMATURE_FW_REACH",
    ]);
}
