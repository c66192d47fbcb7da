//! Fault injection for the virtual bus: what can go wrong (a response dropped, corrupted,
//! cut short, preceded by junk or late; a servo gone silent; a hardware error), which servo
//! it hits, and when, decided by a seeded generator so a failing run can be replayed
//! exactly.
//!
//! The text form, used by `--faults` and [`parse_faults`], is `KIND@TARGET[:OPTION]...`,
//! several separated by commas; see [`FAULT_SYNTAX`]. What the line-noise kinds do to a
//! response's bytes is a [`Garbling`], drawn and applied here so it can be tested without a
//! pty.

use std::fmt;
use std::str::FromStr;
use std::time::Duration;

use armature_core::dynamixel::{HardwareError, ServoId};

use crate::SimError;

/// The fault syntax as a literal, so `concat!` can build help texts from it.
#[macro_export]
#[doc(hidden)]
macro_rules! fault_syntax {
    () => {
        "\
Fault syntax: KIND@TARGET[:OPTION]..., several separated by commas.
  KIND     drop            the response is not sent
           corrupt         one byte of the response is flipped (the client sees a CRC error)
           truncate        only the first k bytes of the response are sent, 1 <= k < its
                           length (the client sees a frame that never completes)
           junk            1 to 8 random bytes, never part of a header, are sent before the
                           intact response (a client that looks for the header skips them)
           garble          each strike is one of: a single bit flipped after the length
                           field (a CRC error), truncate or junk, picked at random
           delay           the response is sent late (option ms=N, default 100 ms; a
                           dynamixel2 client gives up after transfer time + 34 ms)
           silent          the servo stops hearing and answering the bus
           overheating | overload | input-voltage | electrical-shock | motor-encoder
                           a hardware error: the bit in Hardware Error Status (70), torque
                           off, the alert bit in every status until a reboot
  TARGET   a servo ID, or * for every servo
  OPTION   after=K         armed only after the servo has received K instructions
                           (silent and hardware errors strike right after the K-th)
           p=P             probability 0..1 that an armed fault strikes each time (default 1)
           n=N             strike at most N times (all but silent and hardware errors;
                           default no limit)
           ms=N            the delay of `delay`, in milliseconds
Examples:
  --faults drop@2:p=0.1              drop one in ten of servo 2's responses
  --faults corrupt@*:n=3             corrupt the first three responses on the bus
  --faults garble@*:p=0.1            garble one in ten responses on the bus, every way
  --faults truncate@2:after=3:n=1    cut short servo 2's fourth response only
  --faults delay@1:ms=80:after=5     servo 1 answers late from its sixth instruction on
  --faults silent@3:after=10         servo 3 goes quiet after ten instructions
  --faults overheating@2:after=4,drop@1:p=0.5"
    };
}

/// The fault syntax, for `--help` and error messages.
pub const FAULT_SYNTAX: &str = fault_syntax!();

/// What goes wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// The response is not sent.
    Drop,
    /// One byte of the response (after the length field) is changed.
    Corrupt,
    /// Only the first k bytes of the response are sent, 1 <= k < its length.
    Truncate,
    /// 1 to [`MAX_JUNK`] random bytes, never part of a header, go out before the response.
    Junk,
    /// Each strike is a single flipped bit (after the length field), a truncation or junk,
    /// picked at random: every way a noisy cable garbles a reply.
    Garble,
    /// The response is sent this much later than it would be.
    Delay(Duration),
    /// The servo leaves the bus: it neither hears nor answers any more.
    Silent,
    /// A hardware error shuts the servo down (torque off, alert bit until a reboot).
    Hardware(HardwareError),
}

impl FaultKind {
    /// True for faults that act on one response at a time (drop, delay and the line
    /// noise: corrupt, truncate, junk, garble).
    pub fn is_per_response(&self) -> bool {
        !matches!(self, FaultKind::Silent | FaultKind::Hardware(_))
    }
}

/// Which servos a fault hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultTarget {
    /// Every servo (each on its own count).
    All,
    /// The servo with this ID.
    Servo(ServoId),
}

impl FaultTarget {
    /// True when the fault hits the servo with `id`.
    pub fn hits(&self, id: ServoId) -> bool {
        match self {
            FaultTarget::All => true,
            FaultTarget::Servo(t) => *t == id,
        }
    }
}

/// One fault: what, on whom, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What goes wrong.
    pub kind: FaultKind,
    /// On which servo.
    pub target: FaultTarget,
    /// Instructions the servo receives before the fault is armed.
    pub after: u32,
    /// Chance, 0..=1, that an armed fault strikes at each opportunity.
    pub probability: f64,
    /// Most strikes for per-response faults (`None`: no limit).
    pub count: Option<u32>,
}

impl Fault {
    /// A fault that strikes every time from the start.
    pub fn new(kind: FaultKind, target: FaultTarget) -> Fault {
        Fault {
            kind,
            target,
            after: 0,
            probability: 1.0,
            count: None,
        }
    }

    /// Armed after `k` instructions.
    pub fn after(mut self, k: u32) -> Fault {
        self.after = k;
        self
    }

    /// Strikes with probability `p` (clamped to 0..=1).
    pub fn probability(mut self, p: f64) -> Fault {
        self.probability = if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) };
        self
    }

    /// Strikes at most `n` times.
    pub fn count(mut self, n: u32) -> Fault {
        self.count = Some(n);
        self
    }
}

fn kind_name(kind: &FaultKind) -> &'static str {
    match kind {
        FaultKind::Drop => "drop",
        FaultKind::Corrupt => "corrupt",
        FaultKind::Truncate => "truncate",
        FaultKind::Junk => "junk",
        FaultKind::Garble => "garble",
        FaultKind::Delay(_) => "delay",
        FaultKind::Silent => "silent",
        FaultKind::Hardware(HardwareError::Overheating) => "overheating",
        FaultKind::Hardware(HardwareError::Overload) => "overload",
        FaultKind::Hardware(HardwareError::InputVoltage) => "input-voltage",
        FaultKind::Hardware(HardwareError::ElectricalShock) => "electrical-shock",
        FaultKind::Hardware(HardwareError::MotorEncoder) => "motor-encoder",
        // Core's list of hardware errors may grow (it is `#[non_exhaustive]`); the parser
        // knows only the five above, so no fault of another kind can be made from text.
        FaultKind::Hardware(_) => "hardware",
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(kind_name(&self.kind))?;
        match self.target {
            FaultTarget::All => f.write_str("@*")?,
            FaultTarget::Servo(id) => write!(f, "@{id}")?,
        }
        if let FaultKind::Delay(d) = self.kind {
            write!(f, ":ms={}", d.as_millis())?;
        }
        if self.after != 0 {
            write!(f, ":after={}", self.after)?;
        }
        if self.probability != 1.0 {
            write!(f, ":p={}", self.probability)?;
        }
        if let Some(n) = self.count {
            write!(f, ":n={n}")?;
        }
        Ok(())
    }
}

/// The default lateness of a `delay` fault: well past dynamixel2's 34 ms margin.
pub const DEFAULT_DELAY: Duration = Duration::from_millis(100);

impl FromStr for Fault {
    type Err = SimError;

    fn from_str(spec: &str) -> Result<Fault, SimError> {
        let bad = |reason: String| SimError::BadFault {
            spec: spec.to_string(),
            reason,
        };
        let mut parts = spec.trim().split(':');
        let head = parts.next().unwrap_or("");
        let (kind, target) = head
            .split_once('@')
            .ok_or_else(|| bad("expected KIND@TARGET, e.g. drop@2".into()))?;
        let mut kind = match kind.trim().to_ascii_lowercase().as_str() {
            "drop" => FaultKind::Drop,
            "corrupt" => FaultKind::Corrupt,
            "truncate" => FaultKind::Truncate,
            "junk" => FaultKind::Junk,
            "garble" => FaultKind::Garble,
            "delay" => FaultKind::Delay(DEFAULT_DELAY),
            "silent" => FaultKind::Silent,
            "overheating" | "overheat" => FaultKind::Hardware(HardwareError::Overheating),
            "overload" => FaultKind::Hardware(HardwareError::Overload),
            "input-voltage" | "voltage" => FaultKind::Hardware(HardwareError::InputVoltage),
            "electrical-shock" => FaultKind::Hardware(HardwareError::ElectricalShock),
            "motor-encoder" => FaultKind::Hardware(HardwareError::MotorEncoder),
            other => return Err(bad(format!("unknown fault kind {other:?}"))),
        };
        let target = match target.trim() {
            "*" | "all" => FaultTarget::All,
            id => {
                let n: u8 = id
                    .parse()
                    .map_err(|_| bad(format!("target {id:?} is not a servo ID or *")))?;
                let id = ServoId::new(n)
                    .filter(|i| !i.is_broadcast())
                    .ok_or_else(|| bad(format!("{n} is not a servo ID (0..=252)")))?;
                FaultTarget::Servo(id)
            }
        };
        let mut fault = Fault::new(kind, target);
        for option in parts {
            let (key, value) = option
                .split_once('=')
                .ok_or_else(|| bad(format!("option {option:?} is not KEY=VALUE")))?;
            let value = value.trim();
            let number = |what: &str| -> Result<u32, SimError> {
                value.parse().map_err(|e: std::num::ParseIntError| {
                    bad(match e.kind() {
                        std::num::IntErrorKind::PosOverflow => {
                            format!("{what}={value:?} is too large (at most {})", u32::MAX)
                        }
                        _ => format!("{what}={value:?} is not a whole number"),
                    })
                })
            };
            match key.trim() {
                "after" => fault.after = number("after")?,
                "n" | "count" => fault.count = Some(number("n")?),
                "p" => {
                    let p: f64 = value
                        .parse()
                        .map_err(|_| bad(format!("p={value:?} is not a number")))?;
                    if !(0.0..=1.0).contains(&p) {
                        return Err(bad(format!("p={p} is not between 0 and 1")));
                    }
                    fault.probability = p;
                }
                "ms" => {
                    let FaultKind::Delay(_) = kind else {
                        return Err(bad("ms= only applies to delay".into()));
                    };
                    kind = FaultKind::Delay(Duration::from_millis(u64::from(number("ms")?)));
                    fault.kind = kind;
                }
                other => return Err(bad(format!("unknown option {other:?}"))),
            }
        }
        if fault.count.is_some() && !fault.kind.is_per_response() {
            return Err(bad(
                "n= applies to drop, corrupt, truncate, junk, garble and delay; silent and \
                 hardware errors strike once"
                    .into(),
            ));
        }
        Ok(fault)
    }
}

/// Parses a comma-separated list of faults (an empty string is no fault).
pub fn parse_faults(list: &str) -> Result<Vec<Fault>, SimError> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::parse)
        .collect()
}

/// SplitMix64: a tiny, well-mixed generator; the same seed gives the same faults.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in 0..1.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// True with probability `p`; draws nothing for 0 and 1 so certain faults leave the
    /// sequence of the uncertain ones unchanged.
    pub fn chance(&mut self, p: f64) -> bool {
        if p >= 1.0 {
            true
        } else if p <= 0.0 {
            false
        } else {
            self.next_f64() < p
        }
    }

    /// Uniform in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }
}

/// The most junk bytes one `junk` strike sends.
pub const MAX_JUNK: usize = 8;

/// Where a status frame's body starts, after the header (4), the ID and the length (2).
/// Flips stay at or after it so the client takes the whole frame by its length field and
/// sees a CRC mismatch, rather than a frame that never starts or never ends.
const BODY_START: usize = 7;

/// Junk bytes sent before a response, kept inline so a fault event stays `Copy`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Junk {
    bytes: [u8; MAX_JUNK],
    len: usize,
}

impl Junk {
    /// 1 to [`MAX_JUNK`] random bytes, none of them 0xFD.
    fn draw(rng: &mut Rng) -> Junk {
        let len = 1 + rng.below(MAX_JUNK);
        let mut bytes = [0; MAX_JUNK];
        for b in bytes.iter_mut().take(len) {
            // Junk must be noise a receiver skips. Were it to hold a header (FF FF FD 00), a
            // receiver would start a frame there and take its length from the bytes after,
            // swallowing the real response: junk would become a cut-off or corrupt frame,
            // which is truncate's and corrupt's work. A header's third byte is FD, so with no
            // FD in the junk, no header can hold a junk byte, whatever came before (the last
            // frame's tail): the byte one or two after a junk byte is junk or one of the
            // response's opening FF FF.
            let v = rng.below(255) as u8;
            *b = if v >= 0xFD { v + 1 } else { v };
        }
        Junk { bytes, len }
    }

    /// The bytes, in the order sent.
    pub fn bytes(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&self.bytes)
    }
}

/// What line noise did to one response's bytes, as logged in its fault event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Garbling {
    /// Byte `at` of the frame was XORed with `mask`: any nonzero mask for `corrupt`, a
    /// single bit for `garble`.
    Flip {
        /// The byte's index in the frame, from the first header byte.
        at: usize,
        /// The bits flipped.
        mask: u8,
    },
    /// Only the first `kept` bytes of the frame were sent.
    Truncate {
        /// How many bytes went out.
        kept: usize,
    },
    /// These bytes were sent just before the frame.
    Junk(Junk),
}

impl Garbling {
    /// What one strike of `kind` does to a frame of `len` bytes, drawn from `rng`; `None`
    /// for the kinds that leave the bytes alone.
    pub(crate) fn draw(kind: FaultKind, len: usize, rng: &mut Rng) -> Option<Garbling> {
        let flip_at = |rng: &mut Rng| BODY_START + rng.below(len.saturating_sub(BODY_START));
        let truncate = |rng: &mut Rng| Garbling::Truncate {
            kept: 1 + rng.below(len.saturating_sub(1)),
        };
        match kind {
            FaultKind::Corrupt => {
                // Drawn in the order corrupt always drew them, so old seeds replay the same.
                let at = flip_at(rng);
                let mask = 1 + rng.below(255) as u8;
                Some(Garbling::Flip { at, mask })
            }
            FaultKind::Truncate => Some(truncate(rng)),
            FaultKind::Junk => Some(Garbling::Junk(Junk::draw(rng))),
            // A single bit, as a noisy cable flips it, rather than corrupt's random byte:
            // CRC-16 catches every single-bit error, so the client still sees a CRC error.
            FaultKind::Garble => Some(match rng.below(3) {
                0 => {
                    let at = flip_at(rng);
                    let mask = 1 << rng.below(8);
                    Garbling::Flip { at, mask }
                }
                1 => truncate(rng),
                _ => Garbling::Junk(Junk::draw(rng)),
            }),
            FaultKind::Drop | FaultKind::Delay(_) | FaultKind::Silent | FaultKind::Hardware(_) => {
                None
            }
        }
    }

    /// Does it to `frame`, adding junk to `junk` (what goes out before the frame). On a
    /// frame an earlier fault has already cut short, a flip past its end changes nothing.
    pub(crate) fn apply(&self, frame: &mut Vec<u8>, junk: &mut Vec<u8>) {
        match self {
            Garbling::Flip { at, mask } => {
                if let Some(b) = frame.get_mut(*at) {
                    *b ^= mask;
                }
            }
            Garbling::Truncate { kept } => frame.truncate(*kept),
            Garbling::Junk(j) => junk.extend_from_slice(j.bytes()),
        }
    }
}

#[cfg(test)]
mod tests;
