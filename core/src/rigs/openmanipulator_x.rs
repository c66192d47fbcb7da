//! ROBOTIS OpenManipulator-X: four revolute joints and a gripper on XM430-W350 servos
//! (IDs 11..15). Lengths in metres from its URDF; rotations in degrees. The gripper node
//! sits at the end effector and carries servo 15's angle on its x channel.
//!
//! At rest (the base pose, every servo at tick 2048) the arm stands with its upper link
//! vertical and its forearm pointing forward along +x. Key poses: `reach_forward`,
//! `look_left`, `look_right`, `wave_up`, `wave_down`; clips: `demo` (every move, looping),
//! `reach` and `wave` (ping-pong), `look_around` (looping).
//!
//! Generated at build time from `rigs/openmanipulator-x.toml`, which is where the numbers
//! live (with comments on where they come from): edit that file, not this module.

include!(concat!(env!("OUT_DIR"), "/openmanipulator_x.rs"));
