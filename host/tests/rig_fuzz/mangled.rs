//! The shipped rig files with bytes set, flipped, deleted or repeated, and numbers replaced
//! by hostile ones.

use crate::values::number;
use crate::{ARM, HUMANOID};
use proptest::prelude::*;
use proptest::sample::Index;

/// What is done to the bytes of a shipped rig file.
#[derive(Clone, Debug)]
pub(crate) enum ByteEdit {
    /// Set one byte.
    Set(Index, u8),
    /// Flip one bit of a byte.
    Flip(Index, u8),
    /// Remove up to 64 bytes.
    Delete(Index, usize),
    /// Repeat up to 256 bytes right after themselves.
    Duplicate(Index, usize),
    /// Put a hostile number where the n-th number of the file is.
    Number(Index, String),
}

pub(crate) fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    prop_oneof![
        2 => (any::<Index>(), any::<u8>()).prop_map(|(i, b)| ByteEdit::Set(i, b)),
        2 => (any::<Index>(), 0u8..8).prop_map(|(i, b)| ByteEdit::Flip(i, b)),
        1 => (any::<Index>(), 1usize..64).prop_map(|(i, n)| ByteEdit::Delete(i, n)),
        1 => (any::<Index>(), 1usize..256).prop_map(|(i, n)| ByteEdit::Duplicate(i, n)),
        3 => (any::<Index>(), number(70, -100.0..100.0)).prop_map(|(i, n)| ByteEdit::Number(i, n)),
    ]
}

pub(crate) fn apply_bytes(mut bytes: Vec<u8>, edit: &ByteEdit) -> Vec<u8> {
    if bytes.is_empty() {
        return bytes;
    }
    let len = bytes.len();
    match edit {
        ByteEdit::Set(i, b) => bytes[i.index(len)] = *b,
        ByteEdit::Flip(i, bit) => bytes[i.index(len)] ^= 1 << bit,
        ByteEdit::Delete(i, n) => {
            let start = i.index(len);
            bytes.drain(start..(start + n).min(len));
        }
        ByteEdit::Duplicate(i, n) => {
            let start = i.index(len);
            let piece = bytes[start..(start + n).min(len)].to_vec();
            bytes.splice(start..start, piece);
        }
        ByteEdit::Number(i, n) => {
            // The runs of digits (with sign, point and exponent) in the file.
            let mut runs = Vec::new();
            let mut k = 0;
            while k < len {
                if bytes[k].is_ascii_digit() {
                    let start = k;
                    while k < len
                        && (bytes[k].is_ascii_alphanumeric() || b".-+_".contains(&bytes[k]))
                    {
                        k += 1;
                    }
                    runs.push(start..k);
                } else {
                    k += 1;
                }
            }
            if !runs.is_empty() {
                let r = runs[i.index(runs.len())].clone();
                bytes.splice(r, n.bytes());
            }
        }
    }
    bytes
}

pub(crate) fn mangled_rig() -> impl Strategy<Value = String> {
    (prop::bool::ANY, prop::collection::vec(byte_edit(), 1..=6)).prop_map(|(arm, edits)| {
        let base = if arm { ARM } else { HUMANOID }.as_bytes().to_vec();
        let bytes = edits.iter().fold(base, apply_bytes);
        String::from_utf8_lossy(&bytes).into_owned()
    })
}
