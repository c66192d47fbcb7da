//! `armature-core`: hierarchical pose-to-pose animation for servo rigs, with no standard
//! library, no allocator and fixed capacities, so the same code runs on a desktop host and
//! inside microcontroller firmware.
//!
//! Data flows one way: topology ([`hierarchy`]) -> poses ([`pose`], [`pool`]) -> state and
//! kinematics ([`state`], [`kinematics`]). Each layer knows nothing of the ones after it.
//! [`dynamixel`] speaks Protocol 2.0 to the servos and holds the X-series control table.
//!
//! ```
//! use armature_core::hierarchy::{Hierarchy, NodeSpec};
//! use armature_core::pool::{HierarchicalPosePool, KeyPoseEntry, PoseIndex};
//! use armature_core::pose::{Channels, EulerOrder, SpatialPose};
//! use armature_core::state::{HierarchyState, Interpolation};
//!
//! // A two-joint arm: a shoulder at the origin and an elbow one unit along x.
//! static ARM: Hierarchy<2> = match Hierarchy::from_specs(&[
//!     NodeSpec::root("shoulder"),
//!     NodeSpec::child("elbow", 0),
//! ]) {
//!     Ok(h) => h,
//!     Err(_) => panic!("bad hierarchy"),
//! };
//! let pool = HierarchicalPosePool::<2, 2>::from_tables(
//!     &ARM,
//!     EulerOrder::Xyz,
//!     &[Channels::ROTATE_Z, Channels::NONE],
//!     &[SpatialPose::IDENTITY, SpatialPose::translation([1.0, 0.0, 0.0])],
//!     &[&[KeyPoseEntry { node: 0, pose: SpatialPose::rotation([0.0, 0.0, 90.0]) }]],
//! )
//! .unwrap();
//! let mut state = HierarchyState::new(&ARM);
//! state.update(&pool, Interpolation::Step(PoseIndex(1))).unwrap();
//! let elbow = state.object_position(ARM.index_of("elbow").unwrap()).unwrap();
//! assert!((elbow[0]).abs() < 1e-6 && (elbow[1] - 1.0).abs() < 1e-6);
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod clip;
pub mod dynamixel;
pub mod hierarchy;
pub mod kinematics;
pub mod math;
pub mod playback;
pub mod pool;
pub mod pose;
pub mod rigs;
pub mod scene;
pub mod servo;
pub mod state;
