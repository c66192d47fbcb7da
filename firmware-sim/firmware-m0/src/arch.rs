//! The processor: what is the same on every Cortex-M0 and M0+ (an RP2040's cores, an
//! nRF51, an STM32F0), so a port leaves it alone. The reset entry, SysTick as the 100 Hz
//! tick and a microsecond clock on it ([`SysClock`], the clock `armature-bus` times its
//! replies on), sleeping until an interrupt, a take-once cell for the mutable statics, the
//! stack high-water scan, the semihosting exits and the fault handlers. ARMv6-M has no
//! compare-and-swap, so nothing here uses `fetch_add` or `swap`: each shared value has one
//! writer, or is changed with interrupts masked. Each `unsafe` block says why it is sound.
#![allow(unsafe_code)]

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hprintln};

use crate::board;

/// The core clock SysTick counts: 16 MHz on the nRF51 (QEMU's micro:bit clocks SysTick
/// from it); 125 MHz on an RP2040 after the HAL's clock set-up.
pub const SYSCLK_HZ: u32 = 16_000_000;

#[entry]
fn entry() -> ! {
    crate::run()
}

/// SysTick interrupts since the tick started, written by the handler only.
static TICKS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    // Load and store: the handler is the only writer, and ARMv6-M has no atomic add.
    let t = TICKS.load(Ordering::Relaxed);
    TICKS.store(t.wrapping_add(1), Ordering::Release);
}

/// The reload value (counts per period, minus one) while SysTick runs.
static RELOAD: AtomicU32 = AtomicU32::new(0x00FF_FFFF);

/// Takes the core peripherals (once) and returns SysTick.
pub fn take_systick() -> Option<SYST> {
    cortex_m::Peripherals::take().map(|p| p.SYST)
}

/// SysTick over its full 24 bits, no interrupt: for calibration.
pub fn systick_free_run(syst: &mut SYST) {
    syst.disable_interrupt();
    syst.disable_counter();
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    RELOAD.store(0x00FF_FFFF, Ordering::Relaxed);
    syst.enable_counter();
}

/// The periodic tick at `hz`, with its interrupt.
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

/// Counts from `start` to `end`, two readings less than one period apart.
pub fn systick_elapsed(start: u32, end: u32) -> u32 {
    if end <= start {
        start - end
    } else {
        start + RELOAD.load(Ordering::Relaxed) + 1 - end
    }
}

/// The tick count so far.
pub fn ticks() -> u32 {
    TICKS.load(Ordering::Acquire)
}

/// Sleeps until the tick count differs from `last`; returns the new count. Interrupts are
/// masked around the check so a tick between it and `wfi` still wakes `wfi`.
pub fn wait_for_tick(last: u32) -> u32 {
    loop {
        cortex_m::interrupt::disable();
        let now = TICKS.load(Ordering::Acquire);
        if now != last {
            // SAFETY: re-enables the interrupts this function masked; no other critical
            // section is open (the firmware masks nowhere else across a call).
            unsafe { cortex_m::interrupt::enable() };
            return now;
        }
        cortex_m::asm::wfi();
        // SAFETY: as above; the pending interrupt runs now.
        unsafe { cortex_m::interrupt::enable() };
    }
}

/// Sleeps until a byte is received or the tick count differs from `last`.
pub fn wait_for_rx_or_tick(last: u32) {
    cortex_m::interrupt::disable();
    if !board::uart_rx_waiting() && TICKS.load(Ordering::Acquire) == last {
        cortex_m::asm::wfi();
    }
    // SAFETY: as in `wait_for_tick`.
    unsafe { cortex_m::interrupt::enable() };
}

/// Microseconds since the tick started, wrapping: ticks times the period plus what SysTick
/// has counted of this one. Not inlined: the bus reads it from several places.
#[inline(never)]
pub fn micros() -> u32 {
    const COUNTS_PER_US: u32 = SYSCLK_HZ / 1_000_000;
    loop {
        let ticks = TICKS.load(Ordering::Acquire);
        let current = systick_now();
        if TICKS.load(Ordering::Acquire) == ticks {
            let reload = RELOAD.load(Ordering::Relaxed);
            let period_us = (reload + 1) / COUNTS_PER_US;
            let into = reload.saturating_sub(current) / COUNTS_PER_US;
            return ticks.wrapping_mul(period_us).wrapping_add(into);
        }
    }
}

/// The clock `armature-bus` measures its timeouts on, asleep between interrupts while an
/// exchange waits.
pub struct SysClock;

impl armature_bus::Clock for SysClock {
    fn now_us(&mut self) -> u32 {
        micros()
    }

    fn idle(&mut self) {
        wait_for_rx_or_tick(ticks());
    }
}

/// A value in a `static`, built by a `const` constructor (so it lives in `.data`, not on
/// the stack), handed out as `&'static mut` at most once.
pub struct TakeOnce<T> {
    taken: AtomicBool,
    value: UnsafeCell<T>,
}

// SAFETY: the value is reachable only through the one `&mut` that `take` hands out (the
// flag is tested and set with interrupts masked, so a second take returns `None` even from
// an interrupt), so sharing the cell is sound whenever moving the value is (`T: Send`).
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
    #[allow(clippy::mut_from_ref)]
    pub fn take(&'static self) -> Option<&'static mut T> {
        // Test-and-set in a critical section: ARMv6-M has no atomic swap.
        let first = cortex_m::interrupt::free(|_| {
            let taken = self.taken.load(Ordering::Acquire);
            self.taken.store(true, Ordering::Release);
            !taken
        });
        // SAFETY: `first` is true exactly once, so this is the only reference ever made to
        // the value, and the cell is 'static.
        first.then(|| unsafe { &mut *self.value.get() })
    }
}

extern "C" {
    // From cortex-m-rt's link.x: the stack grows down from `_stack_start` to `_stack_end`,
    // painted with STACK_PAINT_VALUE at reset (feature `paint-stack`).
    static _stack_start: u32;
    static _stack_end: u32;
}

/// The stack region's size and how much of it has ever been written, in bytes.
#[derive(Clone, Copy)]
pub struct StackUsage {
    /// Bytes between the end of the statics and the top of RAM.
    pub size: u32,
    /// Bytes from the top down to the deepest scrubbed word.
    pub used: u32,
}

/// Scans the painted stack from its far end up to the first scrubbed word.
pub fn stack_usage() -> StackUsage {
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    let mut addr = bottom;
    while addr < top {
        // SAFETY: every word in [_stack_end, _stack_start) is the stack's RAM, 4-byte
        // aligned (link.x asserts it) and initialised (painted at reset); one thread, and
        // the interrupt handlers never run this deep.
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

/// Ends the run with success (QEMU exits with status 0); on a board without a debugger,
/// sleeps forever.
pub fn exit_success() -> ! {
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

/// Logs `what` and ends the run with failure (QEMU exits with status 1).
pub fn fail(what: &dyn core::fmt::Display) -> ! {
    hprintln!("armature-firmware-m0: error: {}", what);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    // Core never panics on input; a panic here is a firmware bug.
    fail(info)
}

/// Every device interrupt lands here (no device crate); only the UART's is unmasked.
#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    if irqn == board::UART_IRQ as i16 {
        board::uart_interrupt();
    } else {
        hprintln!("armature-firmware-m0: unexpected interrupt {}", irqn);
        debug::exit(debug::EXIT_FAILURE);
        loop {
            cortex_m::asm::wfi();
        }
    }
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    hprintln!(
        "armature-firmware-m0: hard fault at pc={:#010x}",
        frame.pc()
    );
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
