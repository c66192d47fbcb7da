//! Why an update phase could not run ([`StateError`]), with the standard error traits.

use crate::hierarchy::NodeIndex;
use crate::kinematics::KinematicsError;
use crate::pool::PoseIndex;
use crate::pose::RestoreError;
use core::fmt;

/// Why an update phase could not run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StateError {
    /// The pool describes a hierarchy with a different node count than the state's.
    HierarchyMismatch {
        /// The state's node count.
        state: usize,
        /// The pool's node count.
        pool: usize,
    },
    /// A key pose index beyond the pool.
    PoseOutOfRange {
        /// The index.
        pose: PoseIndex,
    },
    /// An inverse could not be formed.
    Kinematics(KinematicsError),
    /// A matrix could not be restored to a pose description.
    Restore {
        /// The node.
        node: NodeIndex,
        /// Why.
        error: RestoreError,
    },
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StateError::HierarchyMismatch { state, pool } => write!(
                f,
                "the pose pool has {pool} nodes but the hierarchy state {state}"
            ),
            StateError::PoseOutOfRange { pose } => write!(f, "key pose {pose} does not exist"),
            StateError::Kinematics(e) => write!(f, "{e}"),
            StateError::Restore { node, error } => write!(f, "node {node}: {error}"),
        }
    }
}

impl core::error::Error for StateError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            StateError::Kinematics(e) => Some(e),
            StateError::Restore { error, .. } => Some(error),
            _ => None,
        }
    }
}

impl From<KinematicsError> for StateError {
    fn from(e: KinematicsError) -> Self {
        StateError::Kinematics(e)
    }
}
