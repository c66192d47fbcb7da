//! The X-series control table as data, so the host, the firmware and the virtual servos
//! share one source: every item's address, size, area, access, valid range and factory
//! default for the XL430-W250 (1060), the XM430-W350 (1020) and the XL330-M288 (1200), as
//! the ROBOTIS e-Manual gives them, plus named constants for the addresses.
//!
//! The three models share addresses; they differ in what exists (the XL430 has no current
//! control, the XL330 has fewer indirect slots and a PWM slope), in limits and in gains.

use core::fmt;

/// A control-table address.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Address(pub u16);

impl fmt::Display for Address {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A model number, as in Model Number (0) and a ping reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct ModelNumber(pub u16);

impl fmt::Display for ModelNumber {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A position in encoder ticks, as in Goal Position (116) and Present Position (132); the
/// same type the servo mapping produces.
pub use crate::servo::Ticks;

/// Model Number (2 bytes, read-only).
pub const MODEL_NUMBER: Address = Address(0);
/// Model Information (4 bytes, read-only).
pub const MODEL_INFORMATION: Address = Address(2);
/// Firmware Version (1 byte, read-only).
pub const FIRMWARE_VERSION: Address = Address(6);
/// ID (1 byte).
pub const ID: Address = Address(7);
/// Baud Rate code (1 byte; see [`baud_rate`]).
pub const BAUD_RATE: Address = Address(8);
/// Return Delay Time in units of 2 us (1 byte).
pub const RETURN_DELAY_TIME: Address = Address(9);
/// Drive Mode (1 byte: bit 0 reverse, bit 2 time-based profile, bit 3 torque on by goal).
pub const DRIVE_MODE: Address = Address(10);
/// Operating Mode (1 byte; see [`OperatingMode`]).
pub const OPERATING_MODE: Address = Address(11);
/// Secondary (Shadow) ID (1 byte; 253 and above switch it off).
pub const SECONDARY_ID: Address = Address(12);
/// Protocol Type (1 byte).
pub const PROTOCOL_TYPE: Address = Address(13);
/// Homing Offset in ticks (4 bytes, signed; present = actual + offset).
pub const HOMING_OFFSET: Address = Address(20);
/// Moving Threshold in 0.229 rpm (4 bytes).
pub const MOVING_THRESHOLD: Address = Address(24);
/// Temperature Limit in degrees Celsius (1 byte).
pub const TEMPERATURE_LIMIT: Address = Address(31);
/// Max Voltage Limit in 0.1 V (2 bytes).
pub const MAX_VOLTAGE_LIMIT: Address = Address(32);
/// Min Voltage Limit in 0.1 V (2 bytes).
pub const MIN_VOLTAGE_LIMIT: Address = Address(34);
/// PWM Limit in 0.113 % (2 bytes).
pub const PWM_LIMIT: Address = Address(36);
/// Current Limit (2 bytes; not on the XL430).
pub const CURRENT_LIMIT: Address = Address(38);
/// Velocity Limit in 0.229 rpm (4 bytes).
pub const VELOCITY_LIMIT: Address = Address(44);
/// Max Position Limit in ticks (4 bytes).
pub const MAX_POSITION_LIMIT: Address = Address(48);
/// Min Position Limit in ticks (4 bytes).
pub const MIN_POSITION_LIMIT: Address = Address(52);
/// Startup Configuration (1 byte; XL430 and XL330).
pub const STARTUP_CONFIGURATION: Address = Address(60);
/// PWM Slope (1 byte; XL330 only).
pub const PWM_SLOPE: Address = Address(62);
/// Shutdown: which hardware errors switch torque off (1 byte, bits as in address 70).
pub const SHUTDOWN: Address = Address(63);
/// Torque Enable (1 byte; EEPROM is writable only while it is 0).
pub const TORQUE_ENABLE: Address = Address(64);
/// LED (1 byte).
pub const LED: Address = Address(65);
/// Status Return Level (1 byte: 0 ping only, 1 ping and reads, 2 all).
pub const STATUS_RETURN_LEVEL: Address = Address(68);
/// Registered Instruction (1 byte, read-only: a Reg Write is waiting).
pub const REGISTERED_INSTRUCTION: Address = Address(69);
/// Hardware Error Status (1 byte, read-only; see `HardwareErrorStatus`).
pub const HARDWARE_ERROR_STATUS: Address = Address(70);
/// Velocity I Gain (2 bytes).
pub const VELOCITY_I_GAIN: Address = Address(76);
/// Velocity P Gain (2 bytes).
pub const VELOCITY_P_GAIN: Address = Address(78);
/// Position D Gain (2 bytes).
pub const POSITION_D_GAIN: Address = Address(80);
/// Position I Gain (2 bytes).
pub const POSITION_I_GAIN: Address = Address(82);
/// Position P Gain (2 bytes).
pub const POSITION_P_GAIN: Address = Address(84);
/// Feedforward 2nd Gain (2 bytes).
pub const FEEDFORWARD_2ND_GAIN: Address = Address(88);
/// Feedforward 1st Gain (2 bytes).
pub const FEEDFORWARD_1ST_GAIN: Address = Address(90);
/// Bus Watchdog in 20 ms (1 byte; 0 switches it off).
pub const BUS_WATCHDOG: Address = Address(98);
/// Goal PWM (2 bytes, signed).
pub const GOAL_PWM: Address = Address(100);
/// Goal Current (2 bytes, signed; not on the XL430).
pub const GOAL_CURRENT: Address = Address(102);
/// Goal Velocity in 0.229 rpm (4 bytes, signed).
pub const GOAL_VELOCITY: Address = Address(104);
/// Profile Acceleration (4 bytes).
pub const PROFILE_ACCELERATION: Address = Address(108);
/// Profile Velocity (4 bytes; 0 means as fast as the limits allow).
pub const PROFILE_VELOCITY: Address = Address(112);
/// Goal Position in ticks (4 bytes, signed).
pub const GOAL_POSITION: Address = Address(116);
/// Realtime Tick in ms (2 bytes, read-only, wraps at 32767).
pub const REALTIME_TICK: Address = Address(120);
/// Moving (1 byte, read-only).
pub const MOVING: Address = Address(122);
/// Moving Status (1 byte, read-only).
pub const MOVING_STATUS: Address = Address(123);
/// Present PWM (2 bytes, signed, read-only).
pub const PRESENT_PWM: Address = Address(124);
/// Present Current (2 bytes, signed, read-only); Present Load on the XL430.
pub const PRESENT_CURRENT: Address = Address(126);
/// Present Load in 0.1 % (XL430; the same address as Present Current).
pub const PRESENT_LOAD: Address = Address(126);
/// Present Velocity in 0.229 rpm (4 bytes, signed, read-only).
pub const PRESENT_VELOCITY: Address = Address(128);
/// Present Position in ticks (4 bytes, signed, read-only).
pub const PRESENT_POSITION: Address = Address(132);
/// Velocity Trajectory (4 bytes, signed, read-only).
pub const VELOCITY_TRAJECTORY: Address = Address(136);
/// Position Trajectory (4 bytes, signed, read-only).
pub const POSITION_TRAJECTORY: Address = Address(140);
/// Present Input Voltage in 0.1 V (2 bytes, read-only).
pub const PRESENT_INPUT_VOLTAGE: Address = Address(144);
/// Present Temperature in degrees Celsius (1 byte, read-only).
pub const PRESENT_TEMPERATURE: Address = Address(146);
/// Backup Ready (1 byte, read-only; XL430 and XL330).
pub const BACKUP_READY: Address = Address(147);
/// Indirect Address 1 (2 bytes); the rest follow every 2 bytes.
pub const INDIRECT_ADDRESS_1: Address = Address(168);

/// The baud rate of a Baud Rate (8) code, in bits per second.
pub const fn baud_rate(code: u8) -> Option<u32> {
    Some(match code {
        0 => 9_600,
        1 => 57_600,
        2 => 115_200,
        3 => 1_000_000,
        4 => 2_000_000,
        5 => 3_000_000,
        6 => 4_000_000,
        7 => 4_500_000,
        _ => return None,
    })
}

/// The Baud Rate (8) code of a baud rate, if it has one. `const` so that a built-in rig's
/// rate is checked when it is compiled.
pub const fn baud_code(bits_per_second: u32) -> Option<u8> {
    let mut code = 0;
    while let Some(rate) = baud_rate(code) {
        if rate == bits_per_second {
            return Some(code);
        }
        code += 1;
    }
    None
}

/// The values of Operating Mode (11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OperatingMode {
    /// 0: current (torque) control.
    Current,
    /// 1: velocity control.
    Velocity,
    /// 3: position control within one turn (the factory setting).
    Position,
    /// 4: position control over many turns.
    ExtendedPosition,
    /// 5: position control with a current limit.
    CurrentBasedPosition,
    /// 16: PWM (voltage) control.
    Pwm,
}

impl OperatingMode {
    /// The mode from its register value.
    pub const fn from_value(value: u8) -> Option<OperatingMode> {
        Some(match value {
            0 => OperatingMode::Current,
            1 => OperatingMode::Velocity,
            3 => OperatingMode::Position,
            4 => OperatingMode::ExtendedPosition,
            5 => OperatingMode::CurrentBasedPosition,
            16 => OperatingMode::Pwm,
            _ => return None,
        })
    }

    /// The register value.
    pub const fn value(self) -> u8 {
        match self {
            OperatingMode::Current => 0,
            OperatingMode::Velocity => 1,
            OperatingMode::Position => 3,
            OperatingMode::ExtendedPosition => 4,
            OperatingMode::CurrentBasedPosition => 5,
            OperatingMode::Pwm => 16,
        }
    }
}

/// Where an item lives: EEPROM keeps its value over power cycles and is writable only with
/// torque off; RAM starts at its default on every power-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Area {
    /// Addresses 0..=63.
    Eeprom,
    /// Addresses 64 and up.
    Ram,
}

/// Whether instructions may write an item.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Access {
    /// Read only (R).
    ReadOnly,
    /// Read and write (RW).
    ReadWrite,
}

/// The values an item accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueRange {
    /// Whatever the item's size holds.
    Any,
    /// From `min` to `max`, inclusive.
    Fixed {
        /// Smallest value.
        min: i64,
        /// Largest value.
        max: i64,
    },
    /// From minus to plus the value of the item at this address (Goal PWM and PWM Limit).
    PlusMinus(Address),
    /// Between the values of two items (Goal Position and the position limits). Holds in
    /// Position Control Mode only; Extended Position takes +-1,048,575 whatever the limits.
    Between {
        /// The item holding the lower bound.
        min: Address,
        /// The item holding the upper bound.
        max: Address,
    },
}

/// One item of a control table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ControlItem {
    /// The e-Manual's name ("Goal Position").
    pub name: &'static str,
    /// First address.
    pub address: Address,
    /// Size in bytes (1, 2 or 4).
    pub size: u16,
    /// EEPROM or RAM.
    pub area: Area,
    /// Read only or read-write.
    pub access: Access,
    /// True when the bytes hold a two's-complement number.
    pub signed: bool,
    /// The factory value, `None` where the e-Manual gives none (measured or goal values).
    pub default: Option<i64>,
    /// The values a write may set.
    pub range: ValueRange,
}

impl ControlItem {
    /// True when `address` is one of the item's bytes.
    pub const fn covers(&self, address: Address) -> bool {
        address.0 >= self.address.0 && (address.0 - self.address.0) < self.size
    }

    /// The smallest and largest values the item's bytes can hold.
    pub const fn raw_bounds(&self) -> (i64, i64) {
        let bits = 8 * self.size as u32;
        if bits == 0 || bits > 32 {
            return (0, 0);
        }
        if self.signed {
            (-(1i64 << (bits - 1)), (1i64 << (bits - 1)) - 1)
        } else {
            (0, (1i64 << bits) - 1)
        }
    }

    /// The value in the first `size` bytes of `bytes` (little endian); `None` if there are
    /// too few, or the size is not 1..=4.
    pub fn decode(&self, bytes: &[u8]) -> Option<i64> {
        if self.size == 0 || self.size > 4 {
            return None;
        }
        let bytes = bytes.get(..usize::from(self.size))?;
        let mut raw = 0u32;
        for (i, &b) in bytes.iter().enumerate() {
            raw |= u32::from(b) << (8 * i);
        }
        let bits = 8 * u32::from(self.size);
        if self.signed && bits < 32 && raw & (1 << (bits - 1)) != 0 {
            Some(i64::from(raw) - (1i64 << bits))
        } else if self.signed && bits == 32 {
            Some(i64::from(raw as i32))
        } else {
            Some(i64::from(raw))
        }
    }

    /// Writes `value`'s low `size` bytes into `out` (little endian); `None` if `out` is short
    /// or the size is over 4.
    pub fn encode(&self, value: i64, out: &mut [u8]) -> Option<()> {
        if self.size > 4 {
            return None;
        }
        let out = out.get_mut(..usize::from(self.size))?;
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = (value >> (8 * i)) as u8;
        }
        Some(())
    }

    /// True when a write of `value` is in range; `read` supplies other items' values for
    /// ranges that depend on them (an unknown bound falls back to the raw bounds).
    pub fn in_range(&self, value: i64, read: impl Fn(Address) -> Option<i64>) -> bool {
        let (raw_min, raw_max) = self.raw_bounds();
        let (min, max) = match self.range {
            ValueRange::Any => (raw_min, raw_max),
            ValueRange::Fixed { min, max } => (min, max),
            ValueRange::PlusMinus(limit) => match read(limit) {
                Some(l) => (-l, l),
                None => (raw_min, raw_max),
            },
            ValueRange::Between { min, max } => {
                (read(min).unwrap_or(raw_min), read(max).unwrap_or(raw_max))
            }
        };
        min <= value && value <= max && raw_min <= value && value <= raw_max
    }
}

/// A run of indirect slots: Indirect Address k (2 bytes each) redirects Indirect Data k.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct IndirectBank {
    /// Address of the bank's first Indirect Address.
    pub first_address: Address,
    /// Address of the bank's first Indirect Data.
    pub first_data: Address,
    /// Number of slots.
    pub count: u16,
    /// Largest address an Indirect Address may point at.
    pub target_max: u16,
}

impl IndirectBank {
    /// The slot item that starts at `address`, if the bank has one.
    fn item(&self, address: Address) -> Option<ControlItem> {
        let a = address.0;
        let in_run = |first: u16, stride: u16| {
            let off = a.checked_sub(first)?;
            (off % stride == 0 && off / stride < self.count).then_some(off / stride)
        };
        if let Some(k) = in_run(self.first_address.0, 2) {
            return Some(ControlItem {
                name: "Indirect Address",
                address,
                size: 2,
                area: Area::Ram,
                access: Access::ReadWrite,
                signed: false,
                default: Some(i64::from(self.first_data.0) + i64::from(k)),
                range: ValueRange::Fixed {
                    min: 64,
                    max: self.target_max as i64,
                },
            });
        }
        in_run(self.first_data.0, 1).map(|_| ControlItem {
            name: "Indirect Data",
            address,
            size: 1,
            area: Area::Ram,
            access: Access::ReadWrite,
            signed: false,
            default: Some(0),
            range: ValueRange::Fixed { min: 0, max: 255 },
        })
    }
}

/// One servo model: its name, number, control table and operating modes.
#[derive(Debug, PartialEq, Eq)]
pub struct Model {
    /// The model's name ("XM430-W350").
    pub name: &'static str,
    /// Its model number.
    pub number: ModelNumber,
    /// Named items in address order (indirect slots are in `indirect`).
    pub items: &'static [ControlItem],
    /// The indirect slots.
    pub indirect: &'static [IndirectBank],
    /// The operating modes it supports.
    pub operating_modes: &'static [OperatingMode],
}

impl Model {
    /// The model with this number, among [`MODELS`].
    pub fn from_number(number: ModelNumber) -> Option<&'static Model> {
        MODELS.iter().copied().find(|m| m.number == number)
    }

    /// The model with this name, ignoring case and a `-T`/`-R` (TTL/RS-485) suffix.
    pub fn from_name(name: &str) -> Option<&'static Model> {
        let upper = |s: &str, suffix: &str| {
            s.len() > suffix.len()
                && s.get(s.len() - suffix.len()..)
                    .is_some_and(|t| t.eq_ignore_ascii_case(suffix))
        };
        let base = if upper(name, "-T") || upper(name, "-R") {
            name.get(..name.len() - 2).unwrap_or(name)
        } else {
            name
        };
        MODELS
            .iter()
            .copied()
            .find(|m| m.name.eq_ignore_ascii_case(base))
    }

    /// The item that starts at `address`.
    pub fn item(&self, address: Address) -> Option<ControlItem> {
        self.items
            .iter()
            .find(|i| i.address == address)
            .copied()
            .or_else(|| self.indirect.iter().find_map(|b| b.item(address)))
    }

    /// The item one of whose bytes is at `address`.
    pub fn item_containing(&self, address: Address) -> Option<ControlItem> {
        self.items
            .iter()
            .find(|i| i.covers(address))
            .copied()
            .or_else(|| {
                self.indirect.iter().find_map(|b| {
                    b.item(address)
                        .or_else(|| b.item(Address(address.0.wrapping_sub(1))))
                        .filter(|i| i.covers(address))
                })
            })
    }

    /// The named item called `name` (as in the e-Manual, ignoring case).
    pub fn item_named(&self, name: &str) -> Option<ControlItem> {
        self.items
            .iter()
            .find(|i| i.name.eq_ignore_ascii_case(name))
            .copied()
    }

    /// The factory value of the item at `address`.
    pub fn default_of(&self, address: Address) -> Option<i64> {
        self.item(address).and_then(|i| i.default)
    }

    /// True when the model has this operating mode.
    pub fn supports(&self, mode: OperatingMode) -> bool {
        self.operating_modes.contains(&mode)
    }

    /// Writes every factory value into a control-table image (items beyond it are skipped).
    pub fn fill_defaults(&self, image: &mut [u8]) {
        let mut put = |item: ControlItem| {
            if let Some(v) = item.default {
                let at = usize::from(item.address.0);
                if let Some(out) = image.get_mut(at..) {
                    let _ = item.encode(v, out);
                }
            }
        };
        self.items.iter().copied().for_each(&mut put);
        for bank in self.indirect {
            for k in 0..bank.count {
                let addr = bank.first_address.0.saturating_add(2 * k);
                if let Some(item) = bank.item(Address(addr)) {
                    put(item);
                }
            }
        }
    }
}

const fn item(
    name: &'static str,
    address: Address,
    size: u16,
    access: Access,
    signed: bool,
    default: Option<i64>,
    range: ValueRange,
) -> ControlItem {
    ControlItem {
        name,
        address,
        size,
        area: if address.0 < 64 {
            Area::Eeprom
        } else {
            Area::Ram
        },
        access,
        signed,
        default,
        range,
    }
}

const fn fixed(min: i64, max: i64) -> ValueRange {
    ValueRange::Fixed { min, max }
}

/// A read-write unsigned item with a factory value and a fixed range.
const fn rw(
    name: &'static str,
    a: Address,
    size: u16,
    default: i64,
    min: i64,
    max: i64,
) -> ControlItem {
    item(
        name,
        a,
        size,
        Access::ReadWrite,
        false,
        Some(default),
        fixed(min, max),
    )
}

/// A read-only item with no factory value.
const fn ro(name: &'static str, a: Address, size: u16, signed: bool) -> ControlItem {
    item(
        name,
        a,
        size,
        Access::ReadOnly,
        signed,
        None,
        ValueRange::Any,
    )
}

use Access::{ReadOnly, ReadWrite};

const MODEL_INFORMATION_ITEM: ControlItem = ro("Model Information", MODEL_INFORMATION, 4, false);
const FIRMWARE_VERSION_ITEM: ControlItem = ro("Firmware Version", FIRMWARE_VERSION, 1, false);
const ID_ITEM: ControlItem = rw("ID", ID, 1, 1, 0, 252);
const RETURN_DELAY_TIME_ITEM: ControlItem =
    rw("Return Delay Time", RETURN_DELAY_TIME, 1, 250, 0, 254);
const DRIVE_MODE_ITEM: ControlItem = rw("Drive Mode", DRIVE_MODE, 1, 0, 0, 13);
const OPERATING_MODE_ITEM: ControlItem = rw("Operating Mode", OPERATING_MODE, 1, 3, 0, 16);
// 253 and above switch the secondary ID off, and that is the factory setting.
const SECONDARY_ID_ITEM: ControlItem = rw("Secondary(Shadow) ID", SECONDARY_ID, 1, 255, 0, 255);
const HOMING_OFFSET_ITEM: ControlItem = item(
    "Homing Offset",
    HOMING_OFFSET,
    4,
    ReadWrite,
    true,
    Some(0),
    fixed(-1_044_479, 1_044_479),
);
const MOVING_THRESHOLD_ITEM: ControlItem = rw("Moving Threshold", MOVING_THRESHOLD, 4, 10, 0, 1023);
const PWM_LIMIT_ITEM: ControlItem = rw("PWM Limit", PWM_LIMIT, 2, 885, 0, 885);
const MAX_POSITION_LIMIT_ITEM: ControlItem =
    rw("Max Position Limit", MAX_POSITION_LIMIT, 4, 4095, 0, 4095);
const MIN_POSITION_LIMIT_ITEM: ControlItem =
    rw("Min Position Limit", MIN_POSITION_LIMIT, 4, 0, 0, 4095);
const STARTUP_CONFIGURATION_ITEM: ControlItem =
    rw("Startup Configuration", STARTUP_CONFIGURATION, 1, 0, 0, 3);
const TORQUE_ENABLE_ITEM: ControlItem = rw("Torque Enable", TORQUE_ENABLE, 1, 0, 0, 1);
const LED_ITEM: ControlItem = rw("LED", LED, 1, 0, 0, 1);
const STATUS_RETURN_LEVEL_ITEM: ControlItem =
    rw("Status Return Level", STATUS_RETURN_LEVEL, 1, 2, 0, 2);
const REGISTERED_INSTRUCTION_ITEM: ControlItem = item(
    "Registered Instruction",
    REGISTERED_INSTRUCTION,
    1,
    ReadOnly,
    false,
    Some(0),
    fixed(0, 1),
);
const HARDWARE_ERROR_STATUS_ITEM: ControlItem = item(
    "Hardware Error Status",
    HARDWARE_ERROR_STATUS,
    1,
    ReadOnly,
    false,
    Some(0),
    ValueRange::Any,
);
const fn gain(name: &'static str, a: Address, default: i64) -> ControlItem {
    rw(name, a, 2, default, 0, 16_383)
}
const FEEDFORWARD_2ND_GAIN_ITEM: ControlItem =
    gain("Feedforward 2nd Gain", FEEDFORWARD_2ND_GAIN, 0);
const FEEDFORWARD_1ST_GAIN_ITEM: ControlItem =
    gain("Feedforward 1st Gain", FEEDFORWARD_1ST_GAIN, 0);
// The table prints 1 ~ 127, but 0 (the factory value) is how the watchdog is switched off.
const BUS_WATCHDOG_ITEM: ControlItem = rw("Bus Watchdog", BUS_WATCHDOG, 1, 0, 0, 127);
const GOAL_PWM_ITEM: ControlItem = item(
    "Goal PWM",
    GOAL_PWM,
    2,
    ReadWrite,
    true,
    None,
    ValueRange::PlusMinus(PWM_LIMIT),
);
const GOAL_CURRENT_ITEM: ControlItem = item(
    "Goal Current",
    GOAL_CURRENT,
    2,
    ReadWrite,
    true,
    None,
    ValueRange::PlusMinus(CURRENT_LIMIT),
);
const GOAL_VELOCITY_ITEM: ControlItem = item(
    "Goal Velocity",
    GOAL_VELOCITY,
    4,
    ReadWrite,
    true,
    None,
    ValueRange::PlusMinus(VELOCITY_LIMIT),
);
const PROFILE_ACCELERATION_ITEM: ControlItem = rw(
    "Profile Acceleration",
    PROFILE_ACCELERATION,
    4,
    0,
    0,
    32_767,
);
const PROFILE_VELOCITY_ITEM: ControlItem =
    rw("Profile Velocity", PROFILE_VELOCITY, 4, 0, 0, 32_767);
const GOAL_POSITION_ITEM: ControlItem = item(
    "Goal Position",
    GOAL_POSITION,
    4,
    ReadWrite,
    true,
    None,
    ValueRange::Between {
        min: MIN_POSITION_LIMIT,
        max: MAX_POSITION_LIMIT,
    },
);
const REALTIME_TICK_ITEM: ControlItem = item(
    "Realtime Tick",
    REALTIME_TICK,
    2,
    ReadOnly,
    false,
    None,
    fixed(0, 32_767),
);
const MOVING_ITEM: ControlItem = item("Moving", MOVING, 1, ReadOnly, false, Some(0), fixed(0, 1));
const MOVING_STATUS_ITEM: ControlItem = item(
    "Moving Status",
    MOVING_STATUS,
    1,
    ReadOnly,
    false,
    Some(0),
    ValueRange::Any,
);
const PRESENT_PWM_ITEM: ControlItem = ro("Present PWM", PRESENT_PWM, 2, true);
const PRESENT_CURRENT_ITEM: ControlItem = ro("Present Current", PRESENT_CURRENT, 2, true);
const PRESENT_VELOCITY_ITEM: ControlItem = ro("Present Velocity", PRESENT_VELOCITY, 4, true);
const PRESENT_POSITION_ITEM: ControlItem = ro("Present Position", PRESENT_POSITION, 4, true);
const VELOCITY_TRAJECTORY_ITEM: ControlItem =
    ro("Velocity Trajectory", VELOCITY_TRAJECTORY, 4, true);
const POSITION_TRAJECTORY_ITEM: ControlItem =
    ro("Position Trajectory", POSITION_TRAJECTORY, 4, true);
const PRESENT_INPUT_VOLTAGE_ITEM: ControlItem =
    ro("Present Input Voltage", PRESENT_INPUT_VOLTAGE, 2, false);
const PRESENT_TEMPERATURE_ITEM: ControlItem =
    ro("Present Temperature", PRESENT_TEMPERATURE, 1, false);
const BACKUP_READY_ITEM: ControlItem = item(
    "Backup Ready",
    BACKUP_READY,
    1,
    ReadOnly,
    false,
    None,
    fixed(0, 1),
);

const fn model_number_item(number: u16) -> ControlItem {
    item(
        "Model Number",
        MODEL_NUMBER,
        2,
        ReadOnly,
        false,
        Some(number as i64),
        ValueRange::Any,
    )
}

/// The two 28-slot indirect banks of the XL430 and the XM430.
const X430_INDIRECT: [IndirectBank; 2] = [
    IndirectBank {
        first_address: INDIRECT_ADDRESS_1,
        first_data: Address(224),
        count: 28,
        target_max: 661,
    },
    IndirectBank {
        first_address: Address(578),
        first_data: Address(634),
        count: 28,
        target_max: 661,
    },
];

const ALL_MODES: [OperatingMode; 6] = [
    OperatingMode::Current,
    OperatingMode::Velocity,
    OperatingMode::Position,
    OperatingMode::ExtendedPosition,
    OperatingMode::CurrentBasedPosition,
    OperatingMode::Pwm,
];

/// XL430-W250 (model 1060): 6.5..12 V, no current sensing, so no current modes.
pub static XL430_W250: Model = Model {
    name: "XL430-W250",
    number: ModelNumber(1060),
    items: &[
        model_number_item(1060),
        MODEL_INFORMATION_ITEM,
        FIRMWARE_VERSION_ITEM,
        ID_ITEM,
        rw("Baud Rate", BAUD_RATE, 1, 1, 0, 7),
        RETURN_DELAY_TIME_ITEM,
        DRIVE_MODE_ITEM,
        OPERATING_MODE_ITEM,
        SECONDARY_ID_ITEM,
        rw("Protocol Type", PROTOCOL_TYPE, 1, 2, 1, 2),
        HOMING_OFFSET_ITEM,
        MOVING_THRESHOLD_ITEM,
        rw("Temperature Limit", TEMPERATURE_LIMIT, 1, 72, 0, 100),
        rw("Max Voltage Limit", MAX_VOLTAGE_LIMIT, 2, 140, 60, 140),
        rw("Min Voltage Limit", MIN_VOLTAGE_LIMIT, 2, 60, 60, 140),
        PWM_LIMIT_ITEM,
        rw("Velocity Limit", VELOCITY_LIMIT, 4, 265, 0, 1023),
        MAX_POSITION_LIMIT_ITEM,
        MIN_POSITION_LIMIT_ITEM,
        STARTUP_CONFIGURATION_ITEM,
        rw("Shutdown", SHUTDOWN, 1, 52, 0, 255),
        TORQUE_ENABLE_ITEM,
        LED_ITEM,
        STATUS_RETURN_LEVEL_ITEM,
        REGISTERED_INSTRUCTION_ITEM,
        HARDWARE_ERROR_STATUS_ITEM,
        gain("Velocity I Gain", VELOCITY_I_GAIN, 1000),
        gain("Velocity P Gain", VELOCITY_P_GAIN, 100),
        gain("Position D Gain", POSITION_D_GAIN, 4000),
        gain("Position I Gain", POSITION_I_GAIN, 0),
        gain("Position P Gain", POSITION_P_GAIN, 640),
        FEEDFORWARD_2ND_GAIN_ITEM,
        FEEDFORWARD_1ST_GAIN_ITEM,
        BUS_WATCHDOG_ITEM,
        GOAL_PWM_ITEM,
        GOAL_VELOCITY_ITEM,
        PROFILE_ACCELERATION_ITEM,
        PROFILE_VELOCITY_ITEM,
        GOAL_POSITION_ITEM,
        REALTIME_TICK_ITEM,
        MOVING_ITEM,
        MOVING_STATUS_ITEM,
        PRESENT_PWM_ITEM,
        item(
            "Present Load",
            PRESENT_LOAD,
            2,
            ReadOnly,
            true,
            None,
            fixed(-1000, 1000),
        ),
        PRESENT_VELOCITY_ITEM,
        PRESENT_POSITION_ITEM,
        VELOCITY_TRAJECTORY_ITEM,
        POSITION_TRAJECTORY_ITEM,
        PRESENT_INPUT_VOLTAGE_ITEM,
        PRESENT_TEMPERATURE_ITEM,
        BACKUP_READY_ITEM,
    ],
    indirect: &X430_INDIRECT,
    operating_modes: &[
        OperatingMode::Velocity,
        OperatingMode::Position,
        OperatingMode::ExtendedPosition,
        OperatingMode::Pwm,
    ],
};

/// XM430-W350 (model 1020): 10..14.8 V, current sensing (2.69 mA a unit), every mode.
pub static XM430_W350: Model = Model {
    name: "XM430-W350",
    number: ModelNumber(1020),
    items: &[
        model_number_item(1020),
        MODEL_INFORMATION_ITEM,
        FIRMWARE_VERSION_ITEM,
        ID_ITEM,
        rw("Baud Rate", BAUD_RATE, 1, 1, 0, 7),
        RETURN_DELAY_TIME_ITEM,
        DRIVE_MODE_ITEM,
        OPERATING_MODE_ITEM,
        SECONDARY_ID_ITEM,
        rw("Protocol Type", PROTOCOL_TYPE, 1, 2, 1, 2),
        HOMING_OFFSET_ITEM,
        MOVING_THRESHOLD_ITEM,
        rw("Temperature Limit", TEMPERATURE_LIMIT, 1, 80, 0, 100),
        rw("Max Voltage Limit", MAX_VOLTAGE_LIMIT, 2, 160, 95, 160),
        rw("Min Voltage Limit", MIN_VOLTAGE_LIMIT, 2, 95, 95, 160),
        PWM_LIMIT_ITEM,
        rw("Current Limit", CURRENT_LIMIT, 2, 1193, 0, 1193),
        rw("Velocity Limit", VELOCITY_LIMIT, 4, 200, 0, 1023),
        MAX_POSITION_LIMIT_ITEM,
        MIN_POSITION_LIMIT_ITEM,
        rw("Shutdown", SHUTDOWN, 1, 52, 0, 255),
        TORQUE_ENABLE_ITEM,
        LED_ITEM,
        STATUS_RETURN_LEVEL_ITEM,
        REGISTERED_INSTRUCTION_ITEM,
        HARDWARE_ERROR_STATUS_ITEM,
        gain("Velocity I Gain", VELOCITY_I_GAIN, 1920),
        gain("Velocity P Gain", VELOCITY_P_GAIN, 100),
        gain("Position D Gain", POSITION_D_GAIN, 0),
        gain("Position I Gain", POSITION_I_GAIN, 0),
        gain("Position P Gain", POSITION_P_GAIN, 800),
        FEEDFORWARD_2ND_GAIN_ITEM,
        FEEDFORWARD_1ST_GAIN_ITEM,
        BUS_WATCHDOG_ITEM,
        GOAL_PWM_ITEM,
        GOAL_CURRENT_ITEM,
        GOAL_VELOCITY_ITEM,
        PROFILE_ACCELERATION_ITEM,
        PROFILE_VELOCITY_ITEM,
        GOAL_POSITION_ITEM,
        REALTIME_TICK_ITEM,
        MOVING_ITEM,
        MOVING_STATUS_ITEM,
        PRESENT_PWM_ITEM,
        PRESENT_CURRENT_ITEM,
        PRESENT_VELOCITY_ITEM,
        PRESENT_POSITION_ITEM,
        VELOCITY_TRAJECTORY_ITEM,
        POSITION_TRAJECTORY_ITEM,
        PRESENT_INPUT_VOLTAGE_ITEM,
        PRESENT_TEMPERATURE_ITEM,
    ],
    indirect: &X430_INDIRECT,
    operating_modes: &ALL_MODES,
};

/// XL330-M288 (model 1200): 3.7..6 V, current in 1 mA units, no 4.5 Mbps, 20 indirect slots.
pub static XL330_M288: Model = Model {
    name: "XL330-M288",
    number: ModelNumber(1200),
    items: &[
        model_number_item(1200),
        MODEL_INFORMATION_ITEM,
        FIRMWARE_VERSION_ITEM,
        ID_ITEM,
        rw("Baud Rate", BAUD_RATE, 1, 1, 0, 6),
        RETURN_DELAY_TIME_ITEM,
        DRIVE_MODE_ITEM,
        OPERATING_MODE_ITEM,
        SECONDARY_ID_ITEM,
        rw("Protocol Type", PROTOCOL_TYPE, 1, 2, 2, 22),
        HOMING_OFFSET_ITEM,
        MOVING_THRESHOLD_ITEM,
        rw("Temperature Limit", TEMPERATURE_LIMIT, 1, 70, 0, 100),
        rw("Max Voltage Limit", MAX_VOLTAGE_LIMIT, 2, 70, 31, 70),
        rw("Min Voltage Limit", MIN_VOLTAGE_LIMIT, 2, 35, 31, 70),
        PWM_LIMIT_ITEM,
        rw("Current Limit", CURRENT_LIMIT, 2, 1750, 0, 1750),
        rw("Velocity Limit", VELOCITY_LIMIT, 4, 445, 0, 2047),
        MAX_POSITION_LIMIT_ITEM,
        MIN_POSITION_LIMIT_ITEM,
        STARTUP_CONFIGURATION_ITEM,
        rw("PWM Slope", PWM_SLOPE, 1, 140, 1, 255),
        rw("Shutdown", SHUTDOWN, 1, 53, 0, 255),
        TORQUE_ENABLE_ITEM,
        LED_ITEM,
        STATUS_RETURN_LEVEL_ITEM,
        REGISTERED_INSTRUCTION_ITEM,
        HARDWARE_ERROR_STATUS_ITEM,
        gain("Velocity I Gain", VELOCITY_I_GAIN, 1600),
        gain("Velocity P Gain", VELOCITY_P_GAIN, 180),
        gain("Position D Gain", POSITION_D_GAIN, 0),
        gain("Position I Gain", POSITION_I_GAIN, 0),
        gain("Position P Gain", POSITION_P_GAIN, 400),
        FEEDFORWARD_2ND_GAIN_ITEM,
        FEEDFORWARD_1ST_GAIN_ITEM,
        BUS_WATCHDOG_ITEM,
        GOAL_PWM_ITEM,
        GOAL_CURRENT_ITEM,
        GOAL_VELOCITY_ITEM,
        PROFILE_ACCELERATION_ITEM,
        PROFILE_VELOCITY_ITEM,
        GOAL_POSITION_ITEM,
        REALTIME_TICK_ITEM,
        MOVING_ITEM,
        MOVING_STATUS_ITEM,
        PRESENT_PWM_ITEM,
        PRESENT_CURRENT_ITEM,
        PRESENT_VELOCITY_ITEM,
        PRESENT_POSITION_ITEM,
        VELOCITY_TRAJECTORY_ITEM,
        POSITION_TRAJECTORY_ITEM,
        PRESENT_INPUT_VOLTAGE_ITEM,
        PRESENT_TEMPERATURE_ITEM,
        BACKUP_READY_ITEM,
    ],
    indirect: &[IndirectBank {
        first_address: INDIRECT_ADDRESS_1,
        first_data: Address(208),
        count: 20,
        target_max: 227,
    }],
    operating_modes: &ALL_MODES,
};

/// Every model this crate knows.
pub static MODELS: [&Model; 3] = [&XL430_W250, &XM430_W350, &XL330_M288];
