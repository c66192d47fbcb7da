//! What a virtual bus records for its callers to inspect afterwards: every instruction frame
//! it received, every Goal Position each servo accepted and every fault that struck, kept
//! as the most recent [`HISTORY`] entries so a simulator left streaming for hours does not
//! grow without bound. It only holds records; what is recorded, and when, is the bus
//! thread's business.

use std::collections::VecDeque;
use std::time::Duration;

use armature_core::dynamixel::{Instruction, ServoId};

use crate::fault::{FaultKind, Garbling};

/// Entries kept in the log, each servo's goal list and the fault record: the most recent
/// ones, so a simulator left streaming for hours does not grow without bound.
pub const HISTORY: usize = 1 << 18;

/// One instruction frame the bus received.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoggedInstruction {
    /// When, by the bus's clock, since it started.
    pub at: Duration,
    /// The instruction.
    pub instruction: Instruction,
    /// The ID it was sent to (broadcast for sync and bulk instructions).
    pub id: ServoId,
    /// Its parameters, unstuffed.
    pub params: Vec<u8>,
}

/// One fault that struck.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultEvent {
    /// When, by the bus's clock, since it started.
    pub at: Duration,
    /// The servo it struck (by its ID at the time).
    pub servo: ServoId,
    /// What happened.
    pub kind: FaultKind,
    /// What it did to the response's bytes (corrupt, truncate, junk, garble); `None` for
    /// the other kinds.
    pub garbling: Option<Garbling>,
}

/// The most recent [`HISTORY`] entries of something.
pub(super) struct History<T>(VecDeque<T>);

impl<T: Clone> History<T> {
    pub(super) fn new() -> History<T> {
        History(VecDeque::new())
    }

    pub(super) fn push(&mut self, item: T) {
        if self.0.len() >= HISTORY {
            self.0.pop_front();
        }
        self.0.push_back(item);
    }

    pub(super) fn extend(&mut self, items: impl IntoIterator<Item = T>) {
        for item in items {
            self.push(item);
        }
    }

    pub(super) fn to_vec(&self) -> Vec<T> {
        self.0.iter().cloned().collect()
    }
}
