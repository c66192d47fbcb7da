//! The board: everything that touches hardware or linker symbols for QEMU's `mps2-an386`
//! (a Cortex-M4F), and the only module of the firmware allowed to use `unsafe`.
//!
//! It holds the reset entry and exception handlers, the CMSDK APB UART0 driver (polled
//! transmit; receive by interrupt into a lock-free ring the application drains once a tick),
//! the SysTick tick source (through cortex-m's safe API) with a microsecond clock on it,
//! [`Uart0`] (UART0 as an `embedded-io` port) and [`SysClock`] (the clock `armature-bus`
//! times its replies on), a take-once cell for the mutable statics, the
//! stack high-water scan and the semihosting exit paths. Each `unsafe` block says why it is
//! sound. Porting to a real Cortex-M4F board means replacing this module (and `memory.x`);
//! the application in `main.rs` does not change.
#![allow(unsafe_code)]

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, AtomicU32, AtomicU8, AtomicUsize, Ordering};
use cortex_m::interrupt::InterruptNumber;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{NVIC, SYST};
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hprintln};

/// The processor clock of QEMU's MPS2 boards (their FPGA images run at 25 MHz); SysTick counts
/// at this rate when clocked from the core.
pub const SYSCLK_HZ: u32 = 25_000_000;

/// The reset entry (cortex-m-rt calls it once `.data`/`.bss` are set up, the FPU is enabled
/// and the stack is painted): hand over to the application.
#[entry]
fn entry() -> ! {
    crate::run()
}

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

// SAFETY: `number` returns 0, a valid external interrupt line of this NVIC (UART0 RX on this
// board), as the trait requires.
unsafe impl InterruptNumber for Uart0Rx {
    fn number(self) -> u16 {
        0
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
fn uart0_rx_interrupt() {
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
pub fn uart0_rx_dropped() -> u32 {
    RX_DROPPED.load(Ordering::Relaxed)
}

/// True when the receive ring holds bytes not yet taken.
fn uart0_rx_waiting() -> bool {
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

    /// Bytes written so far.
    pub fn tx_bytes(&self) -> u64 {
        self.tx_bytes
    }

    /// Polls that found the transmit holding register full (see [`uart0_write`]).
    pub fn tx_full_polls(&self) -> u32 {
        self.tx_full_polls
    }

    /// SysTick counts spent writing, wrapping: the difference of two readings is the
    /// writing between them, so the tick loop can leave it out of its compute figure.
    pub fn tx_counts(&self) -> u32 {
        self.tx_counts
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
        Ok(uart0_rx_waiting())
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

/// The microsecond clock `armature-bus` measures its timeouts on, from SysTick, asleep
/// between interrupts while it waits.
pub struct SysClock;

impl armature_bus::Clock for SysClock {
    fn now_us(&mut self) -> u32 {
        micros()
    }

    fn idle(&mut self) {
        wait_for_rx_or_tick(ticks());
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

// ---------------------------------------------------------------------------------------
// SysTick: the fixed tick, and the counter the instruction measurements read.
// ---------------------------------------------------------------------------------------

/// SysTick interrupts since the tick started; the only state shared with an interrupt.
static TICKS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    TICKS.fetch_add(1, Ordering::Release);
}

/// The SysTick reload value (counts per period, minus one) while the tick runs.
static RELOAD: AtomicU32 = AtomicU32::new(0x00FF_FFFF);

/// Takes the core peripherals (once) and returns SysTick. `None` when taken before.
pub fn take_systick() -> Option<SYST> {
    cortex_m::Peripherals::take().map(|p| p.SYST)
}

/// Lets SysTick free-run over its full 24-bit range with no interrupt: for calibration.
pub fn systick_free_run(syst: &mut SYST) {
    syst.disable_interrupt();
    syst.disable_counter();
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    RELOAD.store(0x00FF_FFFF, Ordering::Relaxed);
    syst.enable_counter();
}

/// Starts the periodic tick at `hz` with its interrupt.
pub fn systick_start(syst: &mut SYST, hz: u32) {
    let reload = SYSCLK_HZ / hz - 1;
    syst.disable_counter();
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(reload);
    syst.clear_current();
    RELOAD.store(reload, Ordering::Relaxed);
    syst.enable_interrupt();
    syst.enable_counter();
}

/// SysTick's current value (it counts down).
#[inline(always)]
pub fn systick_now() -> u32 {
    SYST::get_current()
}

/// Counts elapsed from `start` to `end`, two `systick_now` readings less than one period
/// apart (the counter counts down and wraps at the reload value).
pub fn systick_elapsed(start: u32, end: u32) -> u32 {
    if end <= start {
        start - end
    } else {
        start + RELOAD.load(Ordering::Relaxed) + 1 - end
    }
}

/// Sleeps until the tick counter differs from `last` and returns the new count.
///
/// Interrupts are masked around the check so a SysTick between the check and `wfi` cannot be
/// lost: a pending interrupt still wakes `wfi` while masked, and runs when unmasked.
pub fn wait_for_tick(last: u32) -> u32 {
    loop {
        cortex_m::interrupt::disable();
        let now = TICKS.load(Ordering::Acquire);
        if now != last {
            // SAFETY: re-enables the interrupts this function masked; no critical section
            // of anyone else's is open here (the firmware has no other masking).
            unsafe { cortex_m::interrupt::enable() };
            return now;
        }
        cortex_m::asm::wfi();
        // SAFETY: as above; the pending SysTick runs now and bumps TICKS.
        unsafe { cortex_m::interrupt::enable() };
    }
}

/// The tick count so far.
pub fn ticks() -> u32 {
    TICKS.load(Ordering::Acquire)
}

/// Sleeps until the receive ring holds a byte or the tick counter differs from `last`,
/// masked around the check as in [`wait_for_tick`] so neither wake-up can be lost.
pub fn wait_for_rx_or_tick(last: u32) {
    cortex_m::interrupt::disable();
    if !uart0_rx_waiting() && TICKS.load(Ordering::Acquire) == last {
        cortex_m::asm::wfi();
    }
    // SAFETY: re-enables the interrupts this function masked; no critical section of
    // anyone else's is open here (the firmware has no other masking). A pending interrupt
    // runs now.
    unsafe { cortex_m::interrupt::enable() };
}

/// Microseconds since the tick started, wrapping (after about 71 minutes): the tick count
/// times the period plus what SysTick has counted of the current one. Only while the
/// periodic tick runs ([`systick_start`]). Not inlined: the bus reads it from several
/// places, and one copy is smaller than one each.
#[inline(never)]
pub fn micros() -> u32 {
    const COUNTS_PER_US: u32 = SYSCLK_HZ / 1_000_000;
    loop {
        let ticks = TICKS.load(Ordering::Acquire);
        let current = systick_now();
        // SysTick's exception is taken as soon as the counter wraps, so an unchanged count
        // means `current` belongs to period `ticks`.
        if TICKS.load(Ordering::Acquire) == ticks {
            let reload = RELOAD.load(Ordering::Relaxed);
            let period_us = (reload + 1) / COUNTS_PER_US;
            let into = reload.saturating_sub(current) / COUNTS_PER_US;
            return ticks.wrapping_mul(period_us).wrapping_add(into);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Mutable statics without `static mut`.
// ---------------------------------------------------------------------------------------

/// A value in a `static`, built by a `const` constructor (so it lives in `.data`/`.bss`, not
/// on the stack), handed out as `&'static mut` at most once.
pub struct TakeOnce<T> {
    taken: AtomicBool,
    value: UnsafeCell<T>,
}

// SAFETY: the value is reachable only through the one `&mut` that `take` hands out (the
// atomic swap makes a second take return `None`, even from an interrupt), so sharing the
// cell between contexts is sound whenever moving the value between them is (`T: Send`).
unsafe impl<T: Send> Sync for TakeOnce<T> {}

impl<T> TakeOnce<T> {
    /// A cell holding `value`, not yet taken.
    pub const fn new(value: T) -> Self {
        TakeOnce {
            taken: AtomicBool::new(false),
            value: UnsafeCell::new(value),
        }
    }

    /// The value, the first time; `None` after.
    // A `&mut` from a `&self` is this type's purpose; the atomic flag makes it unique.
    #[allow(clippy::mut_from_ref)]
    pub fn take(&'static self) -> Option<&'static mut T> {
        if self.taken.swap(true, Ordering::AcqRel) {
            return None;
        }
        // SAFETY: the swap above returned false exactly once, so this is the only reference
        // ever made to the value, and the cell is 'static.
        Some(unsafe { &mut *self.value.get() })
    }
}

// ---------------------------------------------------------------------------------------
// Stack high-water mark.
// ---------------------------------------------------------------------------------------

extern "C" {
    // From cortex-m-rt's link.x: the stack grows down from `_stack_start` (the end of RAM)
    // towards `_stack_end` (the end of the statics). With the `paint-stack` feature, reset
    // fills that whole range with `STACK_PAINT_VALUE` before `main`.
    static _stack_start: u32;
    static _stack_end: u32;
}

/// The stack region's size and how much of it has ever been written, in bytes.
#[derive(Clone, Copy)]
pub struct StackUsage {
    /// Bytes between the end of the statics and the top of RAM.
    pub size: u32,
    /// Bytes from the top down to the deepest word whose paint was scrubbed off.
    pub used: u32,
}

/// Scans the painted stack from its far end up to the first scrubbed word.
///
/// A stack frame that reserved space but never wrote it would be missed; the functions here
/// write what they reserve, so the figure is the true depth to within a few words.
pub fn stack_usage() -> StackUsage {
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    let mut addr = bottom;
    while addr < top {
        // SAFETY: every word in [_stack_end, _stack_start) is RAM belonging to the stack,
        // 4-byte aligned (link.x asserts it) and initialised (painted at reset, or written
        // since); reading it races with nothing, as the firmware has one thread and the
        // SysTick handler never runs this deep.
        let word = unsafe { core::ptr::read_volatile(addr as *const u32) };
        if word != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        addr += 4;
    }
    StackUsage {
        size: (top - bottom) as u32,
        used: (top - addr) as u32,
    }
}

// ---------------------------------------------------------------------------------------
// Ending the program: semihosting exit, so QEMU (and the host test) see the outcome.
// ---------------------------------------------------------------------------------------

/// Ends the run with success (QEMU exits with status 0).
pub fn exit_success() -> ! {
    debug::exit(debug::EXIT_SUCCESS);
    // Without a debugger attached (a real board), semihosting does nothing: stop here.
    loop {
        cortex_m::asm::wfi();
    }
}

/// Logs `what` and ends the run with failure (QEMU exits with status 1).
pub fn fail(what: &dyn core::fmt::Display) -> ! {
    hprintln!("armature-firmware: error: {}", what);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    // Core never panics on input (errors are values); a panic here is a firmware bug.
    fail(info)
}

/// Every device interrupt lands here (no device crate, so cortex-m-rt points all 240 vectors
/// at this handler); only UART0 RX is ever unmasked.
#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    if irqn == i16::try_from(Uart0Rx.number()).unwrap_or(-1) {
        uart0_rx_interrupt();
    } else {
        // An exception or interrupt nothing enabled: a firmware bug, stop loudly.
        hprintln!("armature-firmware: unexpected interrupt {}", irqn);
        debug::exit(debug::EXIT_FAILURE);
        loop {
            cortex_m::asm::wfi();
        }
    }
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    // A fault would otherwise spin forever and the host test would only see a timeout.
    hprintln!("armature-firmware: hard fault at pc={:#010x}", frame.pc());
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
