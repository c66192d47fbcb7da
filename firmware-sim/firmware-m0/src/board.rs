//! The board: what a port to another Cortex-M0 part changes, and nothing else. Here it is
//! QEMU's micro:bit (an nRF51822): its UART0 on pins P0.24 (TX) and P0.25 (RX), transmit
//! polled, receive by interrupt into a lock-free ring that the application drains once a
//! tick, and [`Uart`], that UART as an `embedded_io::{Read, ReadReady, Write}` port for
//! `armature-bus`. The processor's own parts (SysTick, the clock, sleeping, the exits) are
//! the same on every Cortex-M0 and live in `arch.rs`.
//!
//! On an RP2040 this module becomes the HAL's set-up: `rp2040_hal::uart::UartPeripheral`
//! on GPIO0/GPIO1 behind the same `embedded-io` impls below (a few lines over its blocking
//! write and its non-blocking read, if the HAL version at hand does not implement the
//! traits itself), or, without the HAL, the PL011's DR and FR registers at 0x4003_4000 in
//! [`uart_write`] and the receive interrupt, IRQ 20 instead of [`UART_IRQ`].
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU32, AtomicU8, AtomicUsize, Ordering};
use cortex_m::interrupt::InterruptNumber;
use cortex_m::peripheral::NVIC;

use crate::arch;

// nRF51 UART0 (nRF51 Series Reference Manual v3.0, chapter 29), as QEMU's nrf51_uart
// emulates it.
const UART_BASE: usize = 0x4000_2000;
const TASKS_STARTRX: usize = 0x000;
const TASKS_STARTTX: usize = 0x008;
const EVENTS_RXDRDY: usize = 0x108;
const EVENTS_TXDRDY: usize = 0x11C;
const INTENSET: usize = 0x304;
const ENABLE: usize = 0x500;
const PSELTXD: usize = 0x50C;
const PSELRXD: usize = 0x514;
const RXD: usize = 0x518;
const TXD: usize = 0x51C;
const BAUDRATE: usize = 0x524;
/// ENABLE's value that turns the UART on.
const ENABLE_UART: u32 = 4;
/// INTENSET bit 2: interrupt on RXDRDY.
const INT_RXDRDY: u32 = 1 << 2;
/// BAUDRATE for 1 Mbps.
const BAUD_1M: u32 = 0x1000_0000;
/// The micro:bit's edge-connector pins for the UART.
const PIN_TX: u32 = 24;
const PIN_RX: u32 = 25;

/// UART0's interrupt line on the nRF51.
#[derive(Clone, Copy)]
pub struct UartIrq;

/// Its number, for the interrupt dispatch in `arch.rs`.
pub const UART_IRQ: u16 = 2;

// SAFETY: `number` returns 2, UART0's line on the nRF51's NVIC, as the trait requires.
unsafe impl InterruptNumber for UartIrq {
    fn number(self) -> u16 {
        UART_IRQ
    }
}

fn write_reg(offset: usize, value: u32) {
    // SAFETY: the UART's registers are memory-mapped at UART_BASE on this part, 4-byte
    // aligned and valid for volatile 32-bit access; only this module names the address.
    // The receive interrupt touches RXD and EVENTS_RXDRDY only, the main loop everything
    // else, so no register is shared between the two.
    unsafe { core::ptr::write_volatile((UART_BASE + offset) as *mut u32, value) }
}

fn read_reg(offset: usize) -> u32 {
    // SAFETY: as in `write_reg`.
    unsafe { core::ptr::read_volatile((UART_BASE + offset) as *const u32) }
}

/// Routes the pins, enables the UART at 1 Mbps, starts both directions and unmasks the
/// receive interrupt. QEMU hands bytes to its `-serial` backend at once whatever the rate.
pub fn uart_init() {
    write_reg(PSELTXD, PIN_TX);
    write_reg(PSELRXD, PIN_RX);
    write_reg(BAUDRATE, BAUD_1M);
    write_reg(ENABLE, ENABLE_UART);
    write_reg(TASKS_STARTTX, 1);
    write_reg(TASKS_STARTRX, 1);
    write_reg(INTENSET, INT_RXDRDY);
    // SAFETY: unmasking can break a critical section that relies on this interrupt staying
    // masked; there is none (the handler touches only the ring's atomics and the UART's
    // receive registers).
    unsafe { NVIC::unmask(UartIrq) };
}

/// Bytes the receive ring holds: a power of two, so indices wrap with a mask; over three
/// rounds of five Sync Read replies (75 bytes) between two drains.
const RX_RING_LEN: usize = 256;

/// The receive ring: written by the interrupt only, read by the main loop only, so loads
/// and stores suffice (the M0 has no compare-and-swap, and needs none here).
static RX_RING: [AtomicU8; RX_RING_LEN] = [const { AtomicU8::new(0) }; RX_RING_LEN];
static RX_HEAD: AtomicUsize = AtomicUsize::new(0);
static RX_TAIL: AtomicUsize = AtomicUsize::new(0);
/// Bytes dropped because the ring was full (written by the interrupt only).
static RX_DROPPED: AtomicU32 = AtomicU32::new(0);

/// The receive interrupt's work: every byte the UART holds into the ring.
pub fn uart_interrupt() {
    while read_reg(EVENTS_RXDRDY) != 0 {
        // The event is cleared before RXD is read: reading RXD lets the next byte in, whose
        // event must not be wiped.
        write_reg(EVENTS_RXDRDY, 0);
        let byte = read_reg(RXD) as u8;
        let head = RX_HEAD.load(Ordering::Relaxed);
        let tail = RX_TAIL.load(Ordering::Acquire);
        if head.wrapping_sub(tail) >= RX_RING_LEN {
            // Load and store, not fetch_add: the interrupt is the only writer.
            let dropped = RX_DROPPED.load(Ordering::Relaxed);
            RX_DROPPED.store(dropped.saturating_add(1), Ordering::Relaxed);
            continue;
        }
        RX_RING[head % RX_RING_LEN].store(byte, Ordering::Relaxed);
        RX_HEAD.store(head.wrapping_add(1), Ordering::Release);
    }
}

/// Moves received bytes into `out`, oldest first; returns how many.
fn uart_read(out: &mut [u8]) -> usize {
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
    RX_TAIL.store(tail, Ordering::Release);
    n
}

/// Bytes the interrupt had to drop.
pub fn uart_rx_dropped() -> u32 {
    RX_DROPPED.load(Ordering::Relaxed)
}

/// True when the ring holds bytes not yet taken.
pub fn uart_rx_waiting() -> bool {
    RX_HEAD.load(Ordering::Acquire) != RX_TAIL.load(Ordering::Relaxed)
}

/// Writes `bytes`, each after the last has left (TXDRDY); returns the polls that found it
/// still in flight.
fn uart_write(bytes: &[u8]) -> u32 {
    let mut busy: u32 = 0;
    for &b in bytes {
        write_reg(EVENTS_TXDRDY, 0);
        write_reg(TXD, u32::from(b));
        while read_reg(EVENTS_TXDRDY) == 0 {
            busy = busy.saturating_add(1);
        }
    }
    busy
}

/// The UART as an `embedded-io` port, with what went out. It cannot fail (`Infallible`).
pub struct Uart {
    tx_bytes: u64,
    tx_busy_polls: u32,
    tx_counts: u32,
}

impl Uart {
    /// Nothing sent yet; [`uart_init`] runs before the first write.
    pub const fn new() -> Uart {
        Uart {
            tx_bytes: 0,
            tx_busy_polls: 0,
            tx_counts: 0,
        }
    }

    /// Bytes written so far.
    pub fn tx_bytes(&self) -> u64 {
        self.tx_bytes
    }

    /// Polls that found a byte still leaving.
    pub fn tx_busy_polls(&self) -> u32 {
        self.tx_busy_polls
    }

    /// SysTick counts spent writing, wrapping, so the tick loop can leave them out.
    pub fn tx_counts(&self) -> u32 {
        self.tx_counts
    }
}

impl embedded_io::ErrorType for Uart {
    type Error = core::convert::Infallible;
}

impl embedded_io::Write for Uart {
    fn write(&mut self, bytes: &[u8]) -> Result<usize, Self::Error> {
        let w0 = arch::systick_now();
        self.tx_busy_polls = self.tx_busy_polls.saturating_add(uart_write(bytes));
        self.tx_bytes += bytes.len() as u64;
        let spent = arch::systick_elapsed(w0, arch::systick_now());
        self.tx_counts = self.tx_counts.wrapping_add(spent);
        Ok(bytes.len())
    }

    /// Every byte has left when `write` returns.
    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl embedded_io::ReadReady for Uart {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        Ok(uart_rx_waiting())
    }
}

impl embedded_io::Read for Uart {
    /// What the ring holds, asleep between interrupts until it holds a byte (the bus asks
    /// only when `read_ready` said so).
    fn read(&mut self, out: &mut [u8]) -> Result<usize, Self::Error> {
        loop {
            let n = uart_read(out);
            if n > 0 || out.is_empty() {
                return Ok(n);
            }
            arch::wait_for_rx_or_tick(arch::ticks());
        }
    }
}
