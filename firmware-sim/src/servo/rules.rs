//! The rules a write must pass before any byte of it lands, as a real servo applies them:
//! whole items only, read-only items and the EEPROM lock, ranges and the limits other items
//! hold, Goal Position by operating mode, the expired Bus Watchdog, and torque under a
//! hardware error; and which side effects a write that passes has. It only checks: storing
//! the bytes and acting on the side effects are the parent module's.

use super::{Servo, WATCHDOG_EXPIRED};
use armature_core::dynamixel::control_table::{
    self as table, Access, Address, Area, ControlItem, OperatingMode, ValueRange,
};
use armature_core::dynamixel::ErrorNumber;

/// Goal Position range in the multi-turn modes (the e-Manual's +-256 turns).
const MULTI_TURN_GOAL: i64 = 1_048_575;

impl Servo {
    /// Checks a write against every rule; on success says which side effects it has.
    pub(super) fn check_write(
        &self,
        address: Address,
        data: &[u8],
    ) -> Result<Touched, ErrorNumber> {
        let start = usize::from(address.0);
        let end = start
            .checked_add(data.len())
            .ok_or(ErrorNumber::AccessError)?;
        if data.is_empty() {
            return Err(ErrorNumber::DataLengthError);
        }
        if end > usize::from(self.end) {
            return Err(ErrorNumber::AccessError);
        }
        let mut touched = Touched::default();
        let mut at = start;
        while at < end {
            let here = Address(at as u16);
            let item = self
                .model
                .item_containing(here)
                .ok_or(ErrorNumber::AccessError)?;
            let item_end = usize::from(item.address.0) + usize::from(item.size);
            if item.address != here || item_end > end {
                return Err(ErrorNumber::DataLengthError);
            }
            if item.access == Access::ReadOnly {
                return Err(ErrorNumber::AccessError);
            }
            if item.area == Area::Eeprom && self.torque_on() {
                return Err(ErrorNumber::AccessError);
            }
            let value = item
                .decode(data.get(at - start..).unwrap_or(&[]))
                .ok_or(ErrorNumber::DataLengthError)?;
            self.check_value(&item, value)?;
            touched.note(item.address);
            at = item_end;
        }
        Ok(touched)
    }

    fn check_value(&self, item: &ControlItem, value: i64) -> Result<(), ErrorNumber> {
        let read = |a: Address| self.value_at(a);
        let in_range = if item.address == table::GOAL_POSITION {
            self.check_goal_position(item, value)?;
            true
        } else {
            item.in_range(value, read)
        };
        match item.range {
            // A bound held by another item is a limit: the e-Manual's Data Limit Error.
            ValueRange::PlusMinus(_) | ValueRange::Between { .. } if !in_range => {
                return Err(ErrorNumber::DataLimitError)
            }
            _ if !in_range => return Err(ErrorNumber::DataRangeError),
            _ => {}
        }
        if item.address == table::OPERATING_MODE {
            let supported = u8::try_from(value)
                .ok()
                .and_then(OperatingMode::from_value)
                .is_some_and(|m| self.model.supports(m));
            if !supported {
                return Err(ErrorNumber::DataRangeError);
            }
        }
        let goal = [
            table::GOAL_PWM,
            table::GOAL_CURRENT,
            table::GOAL_VELOCITY,
            table::GOAL_POSITION,
        ];
        if goal.contains(&item.address) && self.byte(table::BUS_WATCHDOG) == WATCHDOG_EXPIRED {
            // The e-Manual: once the watchdog has expired the goal values are read-only and a
            // write to them returns a Range Error, until Bus Watchdog is set to 0.
            return Err(ErrorNumber::DataRangeError);
        }
        if item.address == table::TORQUE_ENABLE && value != 0 && self.alert() {
            // The e-Manual: "If Torque cannot be enabled, the Result Fail bit in the
            // returned status packet will be set"; a shutdown holds until a reboot.
            return Err(ErrorNumber::ResultFail);
        }
        Ok(())
    }

    /// Goal Position's range depends on the operating mode. The X-series e-Manual: "Min/Max
    /// Position Limit(48, 52) limit maximum and minimum target positions for Position Control
    /// Mode ... Therefore, Goal Position(116) should be configured within the position limit
    /// range. These values are not used in Extended Position Control Mode." The Protocol 2.0
    /// page defines error 6, Data Limit Error, as "Data to be written in the corresponding
    /// Address is outside of the Limit value", so a goal outside the limits is refused with
    /// it (not clamped); the multi-turn modes take +-1,048,575 (a Data Range Error outside).
    fn check_goal_position(&self, item: &ControlItem, value: i64) -> Result<(), ErrorNumber> {
        let (raw_min, raw_max) = item.raw_bounds();
        if value < raw_min || value > raw_max {
            return Err(ErrorNumber::DataRangeError);
        }
        match self.operating_mode() {
            Some(OperatingMode::Position) => {
                let min = self.value_at(table::MIN_POSITION_LIMIT).unwrap_or(raw_min);
                let max = self.value_at(table::MAX_POSITION_LIMIT).unwrap_or(raw_max);
                if value < min || value > max {
                    return Err(ErrorNumber::DataLimitError);
                }
            }
            Some(OperatingMode::ExtendedPosition | OperatingMode::CurrentBasedPosition)
                if value.saturating_abs() > MULTI_TURN_GOAL =>
            {
                return Err(ErrorNumber::DataRangeError);
            }
            _ => {}
        }
        Ok(())
    }
}

/// Which items with side effects a write covers.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Touched {
    pub(super) goal_position: bool,
    pub(super) motion: bool,
    pub(super) watchdog: bool,
    pub(super) torque: bool,
}

impl Touched {
    pub(super) fn union(self, other: Touched) -> Touched {
        Touched {
            goal_position: self.goal_position || other.goal_position,
            motion: self.motion || other.motion,
            watchdog: self.watchdog || other.watchdog,
            torque: self.torque || other.torque,
        }
    }

    fn note(&mut self, address: Address) {
        if address == table::GOAL_POSITION {
            self.goal_position = true;
        }
        if address == table::BUS_WATCHDOG {
            self.watchdog = true;
        }
        if address == table::TORQUE_ENABLE {
            self.torque = true;
        }
        if [
            table::TORQUE_ENABLE,
            table::GOAL_POSITION,
            table::GOAL_VELOCITY,
            table::PROFILE_VELOCITY,
            table::OPERATING_MODE,
            table::DRIVE_MODE,
            table::HOMING_OFFSET,
            table::VELOCITY_LIMIT,
        ]
        .contains(&address)
        {
            self.motion = true;
        }
    }
}
