//! The board: everything that touches this part's hardware for QEMU's `mps2-an386` (a
//! Cortex-M4F), with `cortex_m_common` the only modules of the firmware allowed to use
//! `unsafe`.
//!
//! It holds the CMSDK APB UART0 driver (polled transmit; receive by interrupt into the
//! lock-free ring of `uart_port.rs`, which also makes UART0 the `embedded-io` port the bus
//! runs over) and the core clock SysTick counts. What every Cortex-M core has (the reset
//! entry, SysTick, the clock `armature-bus` times its replies on, the take-once cell, the
//! stack scan, the exits and handlers) is `cortex_m_common.rs`, shared with the Cortex-M0
//! image, as `uart_port.rs` is.
//! Each `unsafe` block says why it is sound. Porting to a real Cortex-M4F board means
//! replacing this module (and `memory.x`); the application in `main.rs` does not change.
#![allow(unsafe_code)]

use cortex_m::interrupt::InterruptNumber;
use cortex_m::peripheral::NVIC;

use crate::uart_port::rx_push;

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

/// The receive interrupt's work: move every byte the UART holds into the ring
/// (`uart_port.rs`).
pub fn uart_interrupt() {
    // Cleared before reading, not after: a byte arriving in between raises the interrupt
    // again instead of having its request wiped (QEMU delivers the next byte as soon as
    // DATA is read).
    uart0_write_reg(UART_INTSTATUS, UART_INTSTATUS_RX);
    while uart0_read_reg(UART_STATE) & UART_STATE_RX_FULL != 0 {
        // Reading DATA takes the byte and frees the one-byte buffer.
        rx_push(uart0_read_reg(UART_DATA) as u8);
    }
}

/// Writes `bytes` on UART0, polling for room before each byte, and returns how many polls
/// found the holding register still full (0 when the line never held the CPU up).
///
/// Polling is nearly free under QEMU when its serial backend takes bytes at once (a file
/// always does; a pty or socket whose reader lags pushes back, and then the polls count real
/// waiting). It is not free on hardware: at 1 Mbps a 39-byte frame keeps the CPU here
/// ~390 µs, so a real board should hand the frame to DMA or a TX interrupt (see the README).
pub fn uart_write(bytes: &[u8]) -> u32 {
    let mut full_polls: u32 = 0;
    for &b in bytes {
        while uart0_read_reg(UART_STATE) & UART_STATE_TX_FULL != 0 {
            full_polls = full_polls.saturating_add(1);
        }
        uart0_write_reg(UART_DATA, u32::from(b));
    }
    full_polls
}
