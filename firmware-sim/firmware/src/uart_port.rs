//! The board's UART as the `embedded-io` port `armature-bus` runs over, shared by the
//! Cortex-M4F image and the Cortex-M0 image (`../firmware-m0` includes this file by
//! `#[path]`): a lock-free receive ring that the UART's interrupt fills and each poll
//! drains, and [`UartPort`], `embedded_io::{Read, ReadReady, Write}` over that ring and the
//! board's polled transmit, counting what went out for the report. Both parts' UARTs hand
//! over one byte at a time, so only the register accesses differ, and those stay in each
//! `board.rs`: its receive interrupt moves bytes in with [`rx_push`], and it supplies
//! `uart_write(bytes) -> u32`, which sends `bytes` and returns the polls that found the
//! transmitter not ready.
//!
//! No `unsafe`: one producer (the interrupt) and one consumer (the loop) need only loads
//! and stores, which the M0, without compare-and-swap, has too.

use core::sync::atomic::{AtomicU32, AtomicU8, AtomicUsize, Ordering};

use crate::board::uart_write;
use crate::cortex_m_common::{systick_elapsed, systick_now, ticks, wait_for_rx_or_tick};
use crate::harness::PortStats;

/// Bytes the receive ring holds: a power of two, so indices wrap with a mask. 256 bytes is
/// over three Sync Read replies' worth for five servos (75 bytes) between two drains.
const RX_RING_LEN: usize = 256;

/// The receive ring: written by the UART's receive interrupt only, read by the tick loop
/// only, so plain atomics suffice (one producer, one consumer, no lock).
static RX_RING: [AtomicU8; RX_RING_LEN] = [const { AtomicU8::new(0) }; RX_RING_LEN];
/// Bytes ever written into the ring (the producer's index, wrapping).
static RX_HEAD: AtomicUsize = AtomicUsize::new(0);
/// Bytes ever taken from the ring (the consumer's index, wrapping).
static RX_TAIL: AtomicUsize = AtomicUsize::new(0);
/// Bytes dropped because the ring was full (written by the interrupt only).
static RX_DROPPED: AtomicU32 = AtomicU32::new(0);

/// The receive interrupt's side: `byte` into the ring, or counted as dropped when it is full.
#[inline(always)]
pub fn rx_push(byte: u8) {
    let head = RX_HEAD.load(Ordering::Relaxed);
    let tail = RX_TAIL.load(Ordering::Acquire);
    if head.wrapping_sub(tail) >= RX_RING_LEN {
        // Load and store, not `fetch_add`: the interrupt is the only writer.
        let dropped = RX_DROPPED.load(Ordering::Relaxed);
        RX_DROPPED.store(dropped.saturating_add(1), Ordering::Relaxed);
        return;
    }
    RX_RING[head % RX_RING_LEN].store(byte, Ordering::Relaxed);
    // Release: the byte is in place before the consumer sees the new head.
    RX_HEAD.store(head.wrapping_add(1), Ordering::Release);
}

/// Moves received bytes into `out`, oldest first, and returns how many (0 when the line has
/// been silent since the last call).
fn rx_take(out: &mut [u8]) -> usize {
    let head = RX_HEAD.load(Ordering::Acquire);
    let mut tail = RX_TAIL.load(Ordering::Relaxed);
    let mut n = 0;
    for slot in out.iter_mut() {
        if tail == head {
            break;
        }
        *slot = RX_RING[tail % RX_RING_LEN].load(Ordering::Relaxed);
        tail = tail.wrapping_add(1);
        n += 1;
    }
    // Release: the slots are read before the producer may reuse them.
    RX_TAIL.store(tail, Ordering::Release);
    n
}

/// True when the receive ring holds bytes not yet taken.
pub fn rx_waiting() -> bool {
    RX_HEAD.load(Ordering::Acquire) != RX_TAIL.load(Ordering::Relaxed)
}

/// The UART as an `embedded-io` port (`Read`, `ReadReady`, `Write`) for `armature-bus`, with
/// what went out. It cannot fail (`Infallible`), so the bus's error paths for it fold away.
pub struct UartPort {
    tx_bytes: u64,
    tx_wait_polls: u32,
    tx_counts: u32,
}

impl UartPort {
    /// Nothing sent yet; the board's UART set-up must run before the first write.
    pub const fn new() -> UartPort {
        UartPort {
            tx_bytes: 0,
            tx_wait_polls: 0,
            tx_counts: 0,
        }
    }
}

impl PortStats for UartPort {
    fn tx_bytes(&self) -> u64 {
        self.tx_bytes
    }

    fn tx_wait_polls(&self) -> u32 {
        self.tx_wait_polls
    }

    fn tx_counts(&self) -> u32 {
        self.tx_counts
    }

    fn rx_dropped(&self) -> u32 {
        RX_DROPPED.load(Ordering::Relaxed)
    }
}

impl embedded_io::ErrorType for UartPort {
    type Error = core::convert::Infallible;
}

impl embedded_io::Write for UartPort {
    /// Takes every byte: the board's transmit polls the UART per byte.
    fn write(&mut self, bytes: &[u8]) -> Result<usize, Self::Error> {
        let w0 = systick_now();
        self.tx_wait_polls = self.tx_wait_polls.saturating_add(uart_write(bytes));
        self.tx_bytes += bytes.len() as u64;
        let spent = systick_elapsed(w0, systick_now());
        self.tx_counts = self.tx_counts.wrapping_add(spent);
        Ok(bytes.len())
    }

    /// Every byte has been handed to the UART when `write` returns, and under QEMU that is
    /// on the line; a real part waits here for its shift register to empty, before a
    /// direction pin turns.
    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl embedded_io::ReadReady for UartPort {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        Ok(rx_waiting())
    }
}

impl embedded_io::Read for UartPort {
    /// What the receive ring holds, sleeping between interrupts until it holds a byte (the
    /// bus asks only when [`embedded_io::ReadReady`] said so, and never sleeps here).
    fn read(&mut self, out: &mut [u8]) -> Result<usize, Self::Error> {
        loop {
            let n = rx_take(out);
            if n > 0 || out.is_empty() {
                return Ok(n);
            }
            wait_for_rx_or_tick(ticks());
        }
    }
}
