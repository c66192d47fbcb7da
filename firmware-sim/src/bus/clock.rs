//! Where the virtual servos' time comes from: the [`Clock`] a bus reads for motion and log
//! timestamps, on real time ([`SystemClock`]) or moved by hand ([`ManualClock`]) so motion
//! tests need not wait. The clocks know nothing of the bus that reads them.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Where the servos' time comes from: motion and log timestamps follow it.
pub trait Clock: Send + Sync {
    /// Time since the clock's epoch.
    fn now(&self) -> Duration;

    /// A clock that moves only when told moves on by `by`; the default, for a clock that
    /// moves by itself, does nothing. A client's busy loop nudges it at each look, as the
    /// look itself would take time.
    fn nudge(&self, by: Duration) {
        let _ = by;
    }

    /// Returns once the clock reads `t` or later, as far as the clock can tell: the default
    /// sleeps the difference in real time once (a clock of another kind may still read
    /// earlier after it).
    fn wait_until(&self, t: Duration) {
        let now = self.now();
        if t > now {
            std::thread::sleep(t - now);
        }
    }
}

/// Real time since the clock was made.
#[derive(Clone, Copy, Debug)]
pub struct SystemClock(Instant);

impl SystemClock {
    /// A clock starting now.
    pub fn new() -> SystemClock {
        SystemClock(Instant::now())
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        SystemClock::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.0.elapsed()
    }
}

/// A clock that moves only when told: motion tests without waiting.
#[derive(Debug, Default)]
pub struct ManualClock(AtomicU64);

impl ManualClock {
    /// A clock at zero.
    pub fn new() -> ManualClock {
        ManualClock(AtomicU64::new(0))
    }

    /// Moves the clock forward.
    pub fn advance(&self, by: Duration) {
        let nanos = u64::try_from(by.as_nanos()).unwrap_or(u64::MAX);
        self.0.fetch_add(nanos, Ordering::SeqCst);
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.0.load(Ordering::SeqCst))
    }

    fn nudge(&self, by: Duration) {
        self.advance(by);
    }

    /// Jumps to `t` (never back): waiting on a manual clock takes no time.
    fn wait_until(&self, t: Duration) {
        let nanos = u64::try_from(t.as_nanos()).unwrap_or(u64::MAX);
        self.0.fetch_max(nanos, Ordering::SeqCst);
    }
}
