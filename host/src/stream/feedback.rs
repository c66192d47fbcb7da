//! The read in flight: the readings of a frame's Sync Read and the goals they are measured
//! against, settled into the summary's tracking error and each servo's misses in a row.

use super::{StreamError, Summary};
use armature_core::dynamixel::bus::{ReadFault, Reading};
use armature_core::dynamixel::ServoId;
use armature_core::servo::Ticks;

/// The Sync Read in flight: its readings and the frame it belongs to (map order).
pub(super) struct Feedback {
    pub(super) ids: Vec<ServoId>,
    pub(super) readings: Vec<Reading>,
    pub(super) goals: Vec<Ticks>,
    pub(super) missed_in_a_row: Vec<u32>,
}

/// What a read's readings say beyond the positions: a servo that reported a hardware error.
pub(super) struct Alert {
    /// The servo's map index.
    pub(super) servo: usize,
    pub(super) field: armature_core::dynamixel::ErrorField,
}

impl Feedback {
    pub(super) fn id(&self, i: usize) -> ServoId {
        self.ids.get(i).copied().unwrap_or(ServoId::BROADCAST)
    }

    /// Accounts for a read whose readings are all in: tracking error, misses in a row. A
    /// hardware error comes back as an [`Alert`] for the caller, who knows the servo's bus.
    pub(super) fn settle(
        &mut self,
        max: u32,
        summary: &mut Summary,
    ) -> Result<Option<Alert>, StreamError> {
        let mut err: Option<u32> = None;
        let mut failing = Vec::new();
        for (i, (r, goal)) in self.readings.iter().zip(&self.goals).enumerate() {
            let Some(count) = self.missed_in_a_row.get_mut(i) else {
                continue;
            };
            match *r {
                Reading::Position(t) => {
                    *count = 0;
                    err = err.max(Some(goal.distance(t)));
                }
                Reading::Missed(ReadFault::Status(field)) if field.alert() => {
                    // A hardware error shuts the servo down: say which one and stop now.
                    return Ok(Some(Alert { servo: i, field }));
                }
                Reading::Missed(fault) => {
                    *count = count.saturating_add(1);
                    summary.missed_replies = summary.missed_replies.saturating_add(1);
                    if *count >= max {
                        failing.push((i, fault));
                    }
                }
                Reading::Pending => {}
            }
        }
        if err.is_some() {
            summary.last_tracking_error_ticks = err;
            summary.max_tracking_error_ticks = summary.max_tracking_error_ticks.max(err);
        }
        if !failing.is_empty() {
            return Err(StreamError::ReadsMissed {
                servos: failing.into_iter().map(|(i, f)| (self.id(i), f)).collect(),
                reads: max,
            });
        }
        Ok(None)
    }
}
