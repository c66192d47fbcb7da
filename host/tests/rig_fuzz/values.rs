//! The values rig files are built from: numbers, names, strings and optional lines, each
//! sane or, `k` percent of the time, hostile.

use proptest::prelude::*;
use proptest::sample::Index;
use std::fmt::Write as _;

// Every generator takes `k`, the percentage of values that are hostile. Half of the built
// files are clean (k = 0) so that the checks after parsing (names, chains, ranges,
// clips, servos) and the property's checks of loaded rigs see plenty of input; the rest
// carry a few or many bad values.

/// `sane`, or `hostile` k percent of the time. (Spelt out rather than as weights 100 - k and
/// k, because a union option may not have a weight of 0.)
pub(crate) fn mix<T: std::fmt::Debug + Clone + 'static>(
    k: u32,
    sane: impl Strategy<Value = T> + 'static,
    hostile: impl Strategy<Value = T> + 'static,
) -> BoxedStrategy<T> {
    match k {
        0 => sane.boxed(),
        100.. => hostile.boxed(),
        _ => prop_oneof![100 - k => sane, k => hostile].boxed(),
    }
}

/// A number in `range` as TOML writes it, or (k percent of the time) something hostile:
/// huge, tiny, NaN, infinite, out of range, not a number at all.
pub(crate) fn number(k: u32, range: std::ops::Range<f64>) -> BoxedStrategy<String> {
    mix(
        k,
        range.prop_map(|v| format!("{v:?}")),
        prop_oneof![
            3 => prop::sample::select(vec![
                "0", "-0.0", "1", "-1", "0.001", "0.0009", "1000", "1000.5", "3600", "3600.5",
                "36000", "-36000.01", "10000", "-10000.5", "1e-9", "1e-320", "4e38", "3e38",
                "1e30", "-1e30", "1e300", "1e400", "nan", "-nan", "inf", "-inf", "+inf", "1e6",
                "9223372036854775807", "-9223372036854775808", "99999999999999999999",
                "0x10", "1_000", "\"5\"", "true", "[]", "{}", "1979-05-27", "",
            ])
            .prop_map(str::to_string),
            1 => (-200i64..200).prop_map(|v| v.to_string()),
            // Any f64 at all; Debug spells NaN "NaN", which TOML refuses, and that is fine.
            1 => any::<f64>().prop_map(|v| format!("{v:?}")),
        ],
    )
}

/// A `[x, y, z]` of numbers in `range`; hostile ones may hold other than three.
pub(crate) fn triple(k: u32, range: std::ops::Range<f64>) -> BoxedStrategy<String> {
    let three = prop::collection::vec(number(k, range.clone()), 3..=3);
    mix(k / 2, three, prop::collection::vec(number(k, range), 0..=6))
        .prop_map(|v| format!("[{}]", v.join(", ")))
        .boxed()
}

/// A name that is not one the rig would use: empty, reserved, too long, unicode, control
/// characters, quotes, anything.
pub(crate) fn odd_name() -> BoxedStrategy<String> {
    prop_oneof![
        2 => prop::sample::select(vec![
            "", "base", "a b", "ジョイント", "é", "\u{7}", "\"", "\\", "\n",
            "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx", "yyyyyyyyyyyyyyyyyyyyyyyyyyyyyyyy", "play:j1",
            "\u{1F916}\u{200D}", "j0 ", "J0",
        ])
        .prop_map(str::to_string),
        1 => "\\PC{0,12}",
    ]
    .boxed()
}

/// Which name something gets: its own (`j3` for joint 3), one from the pool of its kind
/// (so duplicates and references to what is later or absent come up), or an odd one.
#[derive(Clone, Debug)]
pub(crate) enum Naming {
    Own,
    Pool(Index),
    Odd(String),
}

impl Naming {
    /// The name for item `i` of `count` with this prefix; the pool reaches one past the end.
    pub(crate) fn render(&self, prefix: &str, i: usize, count: usize) -> String {
        match self {
            Naming::Own => format!("{prefix}{i}"),
            Naming::Pool(p) => format!("{prefix}{}", p.index(count + 1)),
            Naming::Odd(s) => s.clone(),
        }
    }
}

pub(crate) fn naming(k: u32) -> BoxedStrategy<Naming> {
    mix(
        k,
        Just(Naming::Own),
        prop_oneof![
            any::<Index>().prop_map(Naming::Pool),
            odd_name().prop_map(Naming::Odd),
        ],
    )
}

/// A reference to one of `count` things named `prefix{i}`: usually one that exists.
pub(crate) fn reference(k: u32) -> BoxedStrategy<Naming> {
    mix(
        k,
        any::<Index>().prop_map(Naming::Pool),
        odd_name().prop_map(Naming::Odd),
    )
}

/// A TOML basic string holding `s`.
pub(crate) fn quoted(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A string value: one of `known` (the first `good` of them valid), or, k percent of the
/// time, an invalid one, an odd string or not a string at all.
pub(crate) fn word(k: u32, known: &'static [&'static str], good: usize) -> BoxedStrategy<String> {
    mix(
        k,
        prop::sample::select(&known[..good]).prop_map(quoted),
        prop_oneof![
            3 => prop::sample::select(known).prop_map(quoted),
            1 => odd_name().prop_map(|s| quoted(&s)),
            1 => number(100, 0.0..1.0),
        ],
    )
}

/// One `key = value` line, present `percent` of the time.
pub(crate) fn line(
    key: &'static str,
    percent: u32,
    value: BoxedStrategy<String>,
) -> BoxedStrategy<String> {
    mix(
        percent,
        Just(String::new()),
        value.prop_map(move |v| format!("{key} = {v}\n")),
    )
}
