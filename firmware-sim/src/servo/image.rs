//! The control-table image as bytes and item values: reading and storing an item by its
//! model's layout, where a byte really is once indirect addresses redirect it, and the
//! splitting of a write into runs of real addresses. It applies no rule (that is `rules`)
//! and knows nothing of motion or time.

use super::{Servo, TABLE_LEN};
use armature_core::dynamixel::control_table::{Address, ControlItem, Model};
use armature_core::dynamixel::ErrorNumber;

/// The most separate runs of bytes one write may land on through indirect addresses.
pub(super) const MAX_RUNS: usize = 128;

/// A piece of a write: `len` bytes from `offset` in the data go to `target` on.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Run {
    pub(super) target: u16,
    pub(super) offset: u16,
    pub(super) len: u16,
}

/// One past the last address the model defines, indirect data included.
pub(super) fn table_end(model: &Model) -> u16 {
    let items = model
        .items
        .iter()
        .map(|i| i.address.0.saturating_add(i.size))
        .max()
        .unwrap_or(0);
    let indirect = model
        .indirect
        .iter()
        .map(|b| b.first_data.0.saturating_add(b.count))
        .max()
        .unwrap_or(0);
    let end = items.max(indirect);
    end.min(TABLE_LEN as u16)
}

impl Servo {
    /// Where a byte really is: Indirect Data k stands for the byte Indirect Address k holds.
    pub(super) fn target_of(&self, at: usize) -> u16 {
        let at = at.min(usize::from(u16::MAX)) as u16;
        for bank in self.model.indirect {
            let Some(k) = at.checked_sub(bank.first_data.0) else {
                continue;
            };
            if k < bank.count {
                let slot = bank.first_address.0.saturating_add(2 * k);
                return self
                    .value_at(Address(slot))
                    .and_then(|v| u16::try_from(v).ok())
                    .unwrap_or(at);
            }
        }
        at
    }

    /// Splits a write of `len` bytes at `address` into runs of consecutive real addresses.
    pub(super) fn runs(
        &self,
        address: Address,
        len: usize,
        out: &mut [Run; MAX_RUNS],
    ) -> Result<usize, ErrorNumber> {
        let start = usize::from(address.0);
        if len == 0 {
            return Err(ErrorNumber::DataLengthError);
        }
        if start.saturating_add(len) > usize::from(self.end) {
            return Err(ErrorNumber::AccessError);
        }
        let mut n = 0usize;
        for i in 0..len {
            let target = self.target_of(start + i);
            let extends = n > 0
                && out
                    .get(n - 1)
                    .is_some_and(|r| u32::from(r.target) + u32::from(r.len) == u32::from(target));
            if extends {
                if let Some(r) = out.get_mut(n - 1) {
                    r.len += 1;
                }
            } else {
                let slot = out.get_mut(n).ok_or(ErrorNumber::DataLengthError)?;
                *slot = Run {
                    target,
                    offset: i as u16,
                    len: 1,
                };
                n += 1;
            }
        }
        Ok(n)
    }

    pub(super) fn byte(&self, address: Address) -> u8 {
        self.image.get(usize::from(address.0)).copied().unwrap_or(0)
    }

    pub(super) fn value_of(&self, item: &ControlItem) -> Option<i64> {
        item.decode(self.image.get(usize::from(item.address.0)..)?)
    }

    /// The value of the model's item at `address`.
    pub(super) fn value_at(&self, address: Address) -> Option<i64> {
        let item = self.model.item(address)?;
        self.value_of(&item)
    }

    /// Stores `value` in the item at `address`, bypassing every check (the servo's own
    /// bookkeeping); items the model lacks are left alone.
    pub(super) fn put(&mut self, address: Address, value: i64) {
        if let Some(item) = self.model.item(address) {
            if let Some(out) = self.image.get_mut(usize::from(address.0)..) {
                let _ = item.encode(value, out);
            }
        }
    }
}

/// The data of one run of a write.
pub(super) fn run_data<'d>(data: &'d [u8], run: &Run) -> &'d [u8] {
    let start = usize::from(run.offset);
    data.get(start..start + usize::from(run.len)).unwrap_or(&[])
}
