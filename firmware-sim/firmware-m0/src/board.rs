//! The board: what a port to another Cortex-M0 part changes, and nothing else. Here it is
//! QEMU's micro:bit (an nRF51822): its UART0 on pins P0.24 (TX) and P0.25 (RX), transmit
//! polled, receive by interrupt into the lock-free ring of the M4F image's `uart_port.rs`
//! (which this image includes, and which makes the UART the `embedded_io::{Read,
//! ReadReady, Write}` port for `armature-bus`), and the core clock SysTick counts. The
//! processor's own parts (SysTick, the clock, sleeping, the exits) are the same on every
//! Cortex-M core and live in the M4F image's `cortex_m_common.rs`, included as well.
//!
//! On an RP2040 this module becomes the HAL's set-up: `rp2040_hal::uart::UartPeripheral`
//! on GPIO0/GPIO1, its blocking write behind [`uart_write`] and its receive interrupt
//! feeding the ring (or the HAL's own `embedded-io` impls in place of `uart_port.rs`'s),
//! or, without the HAL, the PL011's DR and FR registers at 0x4003_4000 in [`uart_write`]
//! and the receive interrupt, IRQ 20 instead of [`UART_IRQ`].
#![allow(unsafe_code)]

use cortex_m::interrupt::InterruptNumber;
use cortex_m::peripheral::NVIC;

use crate::uart_port::rx_push;

/// The core clock SysTick counts: 16 MHz on the nRF51 (QEMU's micro:bit clocks SysTick
/// from it); 125 MHz on an RP2040 after the HAL's clock set-up.
pub const SYSCLK_HZ: u32 = 16_000_000;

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

/// Its number, for the interrupt dispatch in `cortex_m_common.rs`.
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

/// The receive interrupt's work: every byte the UART holds into the ring (`uart_port.rs`).
pub fn uart_interrupt() {
    while read_reg(EVENTS_RXDRDY) != 0 {
        // The event is cleared before RXD is read: reading RXD lets the next byte in, whose
        // event must not be wiped.
        write_reg(EVENTS_RXDRDY, 0);
        rx_push(read_reg(RXD) as u8);
    }
}

/// Writes `bytes`, each after the last has left (TXDRDY); returns the polls that found it
/// still in flight.
pub fn uart_write(bytes: &[u8]) -> u32 {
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
