//! What the bus waits for once a request is out: the open Sync Read (which servos it asked,
//! what each one's reply said, when it went out) and the status an acknowledged exchange
//! awaits. Each decides whether a parsed status answers it, so the checks that keep a reply
//! from an ID not asked, a second reply or one of the wrong length from being taken for an
//! answer live in one place; [`Bus`](super::Bus) feeds them frames and decides when they
//! close.

use super::{BusStats, Error, SERVO_COUNT};
use armature_core::dynamixel::bus::{ReadFault, Reading};
use armature_core::dynamixel::{ServoId, StatusPacket};
use armature_core::servo::Ticks;

/// A Sync Read of Present Position, from the request until a poll or close hands its
/// readings over.
#[derive(Clone, Copy, Debug)]
pub(super) struct OpenRead {
    /// The servos asked, in order; slots past `len` hold the broadcast ID, which no reply
    /// matches.
    ids: [ServoId; SERVO_COUNT],
    /// One per servo; slots past `len` are never pending.
    readings: [Reading; SERVO_COUNT],
    /// A frame failed its checks while this servo was the next to answer: if no good reply
    /// comes, its answer was corrupted rather than missing.
    garbled: [bool; SERVO_COUNT],
    len: usize,
    pub(super) sent_tick: u32,
    pub(super) timeout_ticks: u32,
}

impl OpenRead {
    pub(super) fn new(ids: &[ServoId], sent_tick: u32, timeout_ticks: u32) -> OpenRead {
        let mut read = OpenRead {
            ids: [ServoId::BROADCAST; SERVO_COUNT],
            readings: [Reading::Missed(ReadFault::Timeout); SERVO_COUNT],
            garbled: [false; SERVO_COUNT],
            len: ids.len().min(SERVO_COUNT),
            sent_tick,
            timeout_ticks,
        };
        for ((slot, reading), &id) in read.ids.iter_mut().zip(&mut read.readings).zip(ids) {
            *slot = id;
            *reading = Reading::Pending;
        }
        read
    }

    pub(super) fn complete(&self) -> bool {
        !self.readings.contains(&Reading::Pending)
    }

    /// Copies the readings out, the `i`-th servo's into `out[i]`.
    pub(super) fn copy_to(&self, out: &mut [Reading]) {
        for (o, r) in out.iter_mut().zip(&self.readings).take(self.len) {
            *o = *r;
        }
    }

    /// Ends every pending reading; returns how many there were.
    pub(super) fn miss(&mut self) -> u32 {
        let mut missing = 0;
        for (r, &garbled) in self.readings.iter_mut().zip(&self.garbled) {
            if *r == Reading::Pending {
                *r = Reading::Missed(if garbled {
                    ReadFault::Corrupt
                } else {
                    ReadFault::Timeout
                });
                missing += 1;
            }
        }
        missing
    }

    /// A frame failed its checks: it stood in for the reply of the first servo still
    /// pending that no bad frame has stood in for yet (servos answer a Sync Read in order).
    pub(super) fn garble(&mut self) {
        let next = self
            .readings
            .iter()
            .zip(&mut self.garbled)
            .find(|(r, g)| **r == Reading::Pending && !**g);
        if let Some((_, g)) = next {
            *g = true;
        }
    }

    /// Takes `status`, parsed at tick `tick`, as a servo's reply; false when it answers
    /// nothing this read asked.
    pub(super) fn take(
        &mut self,
        status: StatusPacket<'_>,
        tick: u32,
        stats: &mut BusStats,
    ) -> bool {
        let Some(i) = self.ids.iter().position(|&id| id == status.id) else {
            return false;
        };
        let Some(slot) = self.readings.get_mut(i) else {
            return false;
        };
        if *slot != Reading::Pending {
            return false;
        }
        let mut taken = true;
        *slot = if status.error.alert() || status.error.error().is_some() {
            stats.status_errors = stats.status_errors.saturating_add(1);
            Reading::Missed(ReadFault::Status(status.error))
        } else if let &[a, b, c, d] = status.params {
            stats.status_replies = stats.status_replies.saturating_add(1);
            Reading::Position(Ticks(i32::from_le_bytes([a, b, c, d])))
        } else {
            // The servo answered, but not with a position: nothing else will come from it.
            taken = false;
            Reading::Missed(ReadFault::Corrupt)
        };
        if self.complete() {
            stats.reads_complete = stats.reads_complete.saturating_add(1);
            stats.reply_latency_max_ticks = stats
                .reply_latency_max_ticks
                .max(tick.wrapping_sub(self.sent_tick));
        }
        taken
    }
}

/// What an acknowledged exchange waits for: one status from `id` whose data fills `data`.
pub(super) struct Awaiting<'d> {
    pub(super) id: ServoId,
    pub(super) data: &'d mut [u8],
    pub(super) outcome: Option<Result<(), Error>>,
    pub(super) garbled: bool,
}

impl Awaiting<'_> {
    /// Takes `status` as the answer; false when it is not the one awaited.
    pub(super) fn take(&mut self, status: StatusPacket<'_>) -> bool {
        if self.outcome.is_some() || status.id != self.id {
            return false;
        }
        self.outcome = Some(if status.error.alert() || status.error.error().is_some() {
            Err(Error::Status(self.id, status.error))
        } else if status.params.len() != self.data.len() {
            Err(Error::Corrupt(self.id))
        } else {
            for (d, b) in self.data.iter_mut().zip(status.params) {
                *d = *b;
            }
            Ok(())
        });
        true
    }
}
