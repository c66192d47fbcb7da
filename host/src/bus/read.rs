//! The open Sync Read of Present Position and its bookkeeping: which servos have answered,
//! which answers came garbled, when the read closes, and the moving of received bytes
//! through core's [`Receiver`](armature_core::dynamixel::Receiver) into it. Nothing here
//! writes to the port, nor waits longer than its caller allows; the request, the polling
//! and the closing are the parent module's `ServoBus` methods, which must stay together in
//! one trait impl.

use super::{BusError, SerialBus};
use armature_core::dynamixel::bus::{ReadFault, Reading};
use armature_core::dynamixel::{self as dxl, ServoId};
use armature_core::servo::Ticks;
use std::io;
use std::time::{Duration, Instant};

/// The Sync Read of Present Position waiting for its replies.
// Open to the parent module: its `ServoBus` methods make, poll and close the read.
pub(super) struct OpenRead {
    pub(super) ids: Vec<ServoId>,
    pub(super) readings: Vec<Reading>,
    // A frame that failed its checks while this servo was the next to answer: if no good
    // reply comes, the servo's answer was corrupted rather than missing.
    pub(super) garbled: Vec<bool>,
    pub(super) closes_at: Instant,
}

impl OpenRead {
    pub(super) fn complete(&self) -> bool {
        !self.readings.contains(&Reading::Pending)
    }

    pub(super) fn close(&mut self) {
        for (r, garbled) in self.readings.iter_mut().zip(&self.garbled) {
            if *r == Reading::Pending {
                *r = Reading::Missed(if *garbled {
                    ReadFault::Corrupt
                } else {
                    ReadFault::Timeout
                });
            }
        }
    }

    /// Accounts for one frame the receiver produced.
    fn take(
        &mut self,
        frame: Result<Result<dxl::StatusPacket<'_>, dxl::FrameError>, dxl::FrameError>,
    ) {
        let status = match frame {
            Ok(Ok(status)) => status,
            // An instruction: a half-duplex adapter echoing what was sent.
            Ok(Err(_)) => return,
            Err(_) => {
                if let Some(i) = self.readings.iter().position(|r| *r == Reading::Pending) {
                    if let Some(g) = self.garbled.get_mut(i) {
                        *g = true;
                    }
                }
                return;
            }
        };
        let Some(i) = self.ids.iter().position(|&id| id == status.id) else {
            return;
        };
        let Some(slot) = self.readings.get_mut(i) else {
            return;
        };
        if *slot != Reading::Pending {
            return; // a second answer from the same servo: not this request's
        }
        *slot = if status.error.alert() || status.error.error().is_some() {
            Reading::Missed(ReadFault::Status(status.error))
        } else {
            match *status.params {
                [a, b, c, d] => Reading::Position(Ticks(i32::from_le_bytes([a, b, c, d]))),
                _ => {
                    if let Some(g) = self.garbled.get_mut(i) {
                        *g = true;
                    }
                    Reading::Pending
                }
            }
        };
    }
}

impl SerialBus {
    /// Ends the open read, if any: what did not answer is missed.
    pub(super) fn close_read(&mut self) {
        if let Some(read) = self.read.as_mut() {
            read.close();
        }
        self.read = None;
    }

    /// Moves what the port has received into the receiver and accounts for every whole
    /// frame, waiting at most `wait` for the first byte.
    pub(super) fn receive(&mut self, wait: Duration) -> Result<(), BusError> {
        // Millisecond resolution is serial2's; a wait under 1 ms polls once.
        if self.port.set_read_timeout(wait).is_err() {
            // Only on a handle that cannot take a timeout; reading then blocks no longer
            // than the last timeout set, which is harmless.
        }
        let n = match self.port.read(&mut self.chunk) {
            Ok(0) => {
                return Err(self.io(io::Error::from(io::ErrorKind::UnexpectedEof)));
            }
            Ok(n) => n,
            Err(e)
                if e.kind() == io::ErrorKind::TimedOut || e.kind() == io::ErrorKind::WouldBlock =>
            {
                return Ok(())
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => return Ok(()),
            Err(e) => return Err(self.io(e)),
        };
        self.counters.bytes_read += n as u64;
        let chunk = std::mem::take(&mut self.chunk);
        let mut rest = chunk.get(..n).unwrap_or(&[]);
        while !rest.is_empty() {
            let taken = self.rx.push(rest);
            rest = rest.get(taken..).unwrap_or(&[]);
            self.drain_frames();
            if taken == 0 {
                // Full with no frame to take out: start afresh rather than spin.
                self.rx.clear();
                self.counters.bad_frames += 1;
            }
        }
        self.chunk = chunk;
        Ok(())
    }

    pub(super) fn drain_frames(&mut self) {
        while let Some(next) = self.rx.next_frame() {
            if next.is_err() {
                self.counters.bad_frames += 1;
            }
            // With no read open, nobody asked: stale bytes of a closed request.
            if let Some(read) = self.read.as_mut() {
                read.take(next.map(|f| f.status()));
            }
        }
    }
}
