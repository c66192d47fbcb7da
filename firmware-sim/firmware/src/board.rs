//! The board: everything that touches this part's hardware for QEMU's `mps2-an386` (a
//! Cortex-M4F), with `cortex_m_common` the only modules of the firmware allowed to use
//! `unsafe`.
//!
//! It holds the CMSDK APB UART0 driver (polled transmit; receive by interrupt into a
//! lock-free ring the application drains once a tick), [`Uart0`] (UART0 as an `embedded-io`
//! port) and the core clock SysTick counts. What every Cortex-M core has (the reset entry,
//! SysTick, the clock `armature-bus` times its replies on, the take-once cell, the stack
//! scan, the exits and handlers) is `cortex_m_common.rs`, shared with the Cortex-M0 image.
//! Each `unsafe` block says why it is sound. Porting to a real Cortex-M4F board means
//! replacing this module (and `memory.x`); the application in `main.rs` does not change.
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU32, AtomicU8, AtomicUsize, Ordering};
use cortex_m::interrupt::InterruptNumber;
use cortex_m::peripheral::NVIC;

use crate::cortex_m_common::{systick_elapsed, systick_now, ticks, wait_for_rx_or_tick};
use crate::harness::PortStats;

/// The processor clock of QEMU's MPS2 boards (their FPGA images run at 25 MHz); SysTick counts
/// at this rate when clocked from the core.
pub const SYSCLK_HZ: u32 = 25_000_000;

// ---------------------------------------------------------------------------------------
// UART0: CMSDK APB UART (ARM DDI 0479), at 0x4000_4000 on mps2-an386.
// ---------------------------------------------------------------------------------------

const UART0_BASE: usize = 0x4000_4000;
const UART_DATA: usize = 0x00;
const UART_STATE: usize = 0x04;
const UART_CTRL: usize = 0x08;
const UART_INTSTATUS: usize = 0x0C;
const UART_BAUDDIV: usize = 0x10;
/// STATE bit 0: the transmit holding register is full.
const UART_STATE_TX_FULL: u32 = 1 << 0;
/// STATE bit 1: the receive buffer (one byte; the CMSDK UART has no FIFO) holds a byte.
const UART_STATE_RX_FULL: u32 = 1 << 1;
/// CTRL: bit 0 enables the transmitter, bit 1 the receiver, bit 3 the receive interrupt.
const UART_CTRL_TX_RX_ENABLE_RX_INT: u32 = 0b1011;
/// INTSTATUS bit 1: a byte was received; write 1 to clear.
const UART_INTSTATUS_RX: u32 = 1 << 1;

/// UART0's receive interrupt: IRQ 0 on mps2-an385/an386 (QEMU's `hw/arm/mps2.c` wires UART0
/// RX to 0 and TX to 1).
#[derive(Clone, Copy)]
struct Uart0Rx;

/// Its number, for the interrupt dispatch in `cortex_m_common.rs`.
pub const UART_IRQ: u16 = 0;

// SAFETY: `number` returns 0, a valid external interrupt line of this NVIC (UART0 RX on this
// board), as the trait requires.
unsafe impl InterruptNumber for Uart0Rx {
    fn number(self) -> u16 {
        UART_IRQ
    }
}

fn uart0_write_reg(offset: usize, value: u32) {
    // SAFETY: UART0's registers are memory-mapped at UART0_BASE on this board, 4-byte aligned
    // and valid for volatile 32-bit access; nothing else in the firmware aliases them (only
    // this module names the address), and the firmware runs on one core with no UART
    // interrupt, so there is no concurrent access.
    unsafe { core::ptr::write_volatile((UART0_BASE + offset) as *mut u32, value) }
}

fn uart0_read_reg(offset: usize) -> u32 {
    // SAFETY: as in `uart0_write_reg`; reading STATE/DATA has no side effect we rely on.
    unsafe { core::ptr::read_volatile((UART0_BASE + offset) as *const u32) }
}

/// Enables UART0 at `baud` (BAUDDIV = SYSCLK / baud; the CMSDK UART needs at least 16),
/// transmitter and receiver, and its receive interrupt. QEMU sends bytes to its `-serial`
/// backend at once whatever the divider; a real board's line rate follows it.
pub fn uart0_init(baud: u32) {
    let div = (SYSCLK_HZ / baud).max(16);
    uart0_write_reg(UART_BAUDDIV, div);
    uart0_write_reg(UART_CTRL, UART_CTRL_TX_RX_ENABLE_RX_INT);
    // SAFETY: unmasking can break a critical section that relies on this interrupt staying
    // masked; there is none (the handler touches only the RX ring's atomics and UART0's RX
    // registers, which nothing else reads).
    unsafe { NVIC::unmask(Uart0Rx) };
}

/// Bytes the receive ring holds: a power of two, so indices wrap with a mask. 256 bytes is
/// over three Sync Read replies' worth for five servos (75 bytes) between two drains.
const RX_RING_LEN: usize = 256;

/// The receive ring: written by the UART0 RX interrupt only, read by the tick loop only, so
/// plain atomics suffice (one producer, one consumer, no lock, no `unsafe`).
static RX_RING: [AtomicU8; RX_RING_LEN] = [const { AtomicU8::new(0) }; RX_RING_LEN];
/// Bytes ever written into the ring (the producer's index, wrapping).
static RX_HEAD: AtomicUsize = AtomicUsize::new(0);
/// Bytes ever taken from the ring (the consumer's index, wrapping).
static RX_TAIL: AtomicUsize = AtomicUsize::new(0);
/// Bytes dropped because the ring was full.
static RX_DROPPED: AtomicU32 = AtomicU32::new(0);

/// The receive interrupt's work: move every byte the UART holds into the ring.
pub fn uart_interrupt() {
    // Cleared before reading, not after: a byte arriving in between raises the interrupt
    // again instead of having its request wiped (QEMU delivers the next byte as soon as
    // DATA is read).
    uart0_write_reg(UART_INTSTATUS, UART_INTSTATUS_RX);
    while uart0_read_reg(UART_STATE) & UART_STATE_RX_FULL != 0 {
        // Reading DATA takes the byte and frees the one-byte buffer.
        let byte = uart0_read_reg(UART_DATA) as u8;
        let head = RX_HEAD.load(Ordering::Relaxed);
        let tail = RX_TAIL.load(Ordering::Acquire);
        if head.wrapping_sub(tail) >= RX_RING_LEN {
            RX_DROPPED.fetch_add(1, Ordering::Relaxed);
            continue;
        }
        RX_RING[head % RX_RING_LEN].store(byte, Ordering::Relaxed);
        // Release: the byte is in place before the consumer sees the new head.
        RX_HEAD.store(head.wrapping_add(1), Ordering::Release);
    }
}

/// Moves received bytes into `out`, oldest first, and returns how many (0 when the line has
/// been silent since the last call).
pub fn uart0_read(out: &mut [u8]) -> usize {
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

/// Bytes the receive interrupt had to drop because the ring was full.
fn uart0_rx_dropped() -> u32 {
    RX_DROPPED.load(Ordering::Relaxed)
}

/// True when the receive ring holds bytes not yet taken.
pub fn uart_rx_waiting() -> bool {
    RX_HEAD.load(Ordering::Acquire) != RX_TAIL.load(Ordering::Relaxed)
}

/// UART0 as an `embedded-io` port (`Read`, `ReadReady`, `Write`) for `armature-bus`, with
/// what went out. It cannot fail (`Infallible`), so the bus's error paths for it fold away.
pub struct Uart0 {
    tx_bytes: u64,
    tx_full_polls: u32,
    tx_counts: u32,
}

impl Uart0 {
    /// Nothing sent yet; [`uart0_init`] must run before the first write.
    pub const fn new() -> Uart0 {
        Uart0 {
            tx_bytes: 0,
            tx_full_polls: 0,
            tx_counts: 0,
        }
    }
}

impl PortStats for Uart0 {
    fn tx_bytes(&self) -> u64 {
        self.tx_bytes
    }

    /// Polls that found the transmit holding register full (see [`uart0_write`]).
    fn tx_wait_polls(&self) -> u32 {
        self.tx_full_polls
    }

    fn tx_counts(&self) -> u32 {
        self.tx_counts
    }

    fn rx_dropped(&self) -> u32 {
        uart0_rx_dropped()
    }
}

impl embedded_io::ErrorType for Uart0 {
    type Error = core::convert::Infallible;
}

impl embedded_io::Write for Uart0 {
    /// Takes every byte: the transmit loop polls the holding register per byte.
    fn write(&mut self, bytes: &[u8]) -> Result<usize, Self::Error> {
        let w0 = systick_now();
        self.tx_full_polls = self.tx_full_polls.saturating_add(uart0_write(bytes));
        self.tx_bytes += bytes.len() as u64;
        let spent = systick_elapsed(w0, systick_now());
        self.tx_counts = self.tx_counts.wrapping_add(spent);
        Ok(bytes.len())
    }

    /// Nothing to wait for under QEMU, whose UART hands each byte on as it is written; a
    /// real part waits here for its shift register to empty, before a direction pin turns.
    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl embedded_io::ReadReady for Uart0 {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        Ok(uart_rx_waiting())
    }
}

impl embedded_io::Read for Uart0 {
    /// What the receive ring holds, sleeping between interrupts until it holds a byte (the
    /// bus asks only when [`embedded_io::ReadReady`] said so, and never sleeps here).
    fn read(&mut self, out: &mut [u8]) -> Result<usize, Self::Error> {
        loop {
            let n = uart0_read(out);
            if n > 0 || out.is_empty() {
                return Ok(n);
            }
            wait_for_rx_or_tick(ticks());
        }
    }
}

/// Writes `bytes` on UART0, polling for room before each byte, and returns how many polls
/// found the holding register still full (0 when the line never held the CPU up).
///
/// Polling is nearly free under QEMU when its serial backend takes bytes at once (a file
/// always does; a pty or socket whose reader lags pushes back, and then the polls count real
/// waiting). It is not free on hardware: at 1 Mbps a 39-byte frame keeps the CPU here
/// ~390 µs, so a real board should hand the frame to DMA or a TX interrupt (see the README).
pub fn uart0_write(bytes: &[u8]) -> u32 {
    let mut full_polls: u32 = 0;
    for &b in bytes {
        while uart0_read_reg(UART_STATE) & UART_STATE_TX_FULL != 0 {
            full_polls = full_polls.saturating_add(1);
        }
        uart0_write_reg(UART_DATA, u32::from(b));
    }
    full_polls
}
