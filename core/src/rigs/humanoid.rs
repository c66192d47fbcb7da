//! The reference humanoid: the 32-joint skeleton of the lab's reference design (z up, the
//! root 3.6 units above the ground), its channels, its base pose, and three key poses that
//! each move a telling subset of joints: arms raised with elbows bent (`arms_raised`), a
//! knee bend (`knee_bend`), and the root stepping and turning (`step_turn`). The clip
//! `key_poses` shows the three in a loop, a second each (the lab's clip).
//!
//! Signs: "_r" joints sit at +x, "_l" at -x; the figure faces +y (its knees bend towards +y).
//! Every animated rotation channel of every joint but the root drives one XL330-M288 servo,
//! at its middle tick in the base pose.
//!
//! Generated at build time from `rigs/humanoid.toml`: edit that file, not this module.

include!(concat!(env!("OUT_DIR"), "/humanoid.rs"));
