//! The exit policy: what happens to torque when a stream ends, whatever ended it, on one
//! bus or on every bus of a rig, each servo tried again while the bus may still be clearing.

use super::{Bus, OnExit};
use crate::rig::Rig;
use armature_core::dynamixel::ServoId;

/// What the exit policy did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExitPolicyReport {
    /// In words, for the terminal.
    pub text: String,
    /// True when every servo is as the policy says (false when some could not be reached).
    pub reached_all: bool,
}

/// Applies the exit policy on every servo that still answers; says what it did.
pub fn apply_exit_policy(bus: &mut Bus<'_>, rig: &Rig, on_exit: OnExit) -> ExitPolicyReport {
    apply_exit_policy_to(bus, &rig.servo_ids(), on_exit)
}

/// [`apply_exit_policy`] on the servos `ids` (those on this bus).
pub fn apply_exit_policy_to(
    bus: &mut Bus<'_>,
    ids: &[ServoId],
    on_exit: OnExit,
) -> ExitPolicyReport {
    match on_exit {
        OnExit::Hold => ExitPolicyReport {
            text: "torque held (servos keep the last goal)".to_string(),
            reached_all: true,
        },
        OnExit::Release => {
            // Releasing is what keeps a faulty arm from fighting on, so a servo that did not
            // acknowledge is tried again (each try already retries with a quiet time), while
            // the bus may still be clearing after the fault.
            let mut pending = ids.to_vec();
            let mut failed: Vec<String> = Vec::new();
            for _ in 0..EXIT_POLICY_PASSES {
                failed.clear();
                pending.retain(|&id| match bus.set_torque(id, false) {
                    Ok(()) => false,
                    Err(e) => {
                        failed.push(crate::error_text(&e));
                        true
                    }
                });
                if pending.is_empty() {
                    break;
                }
            }
            if failed.is_empty() {
                ExitPolicyReport {
                    text: "torque released".to_string(),
                    reached_all: true,
                }
            } else {
                ExitPolicyReport {
                    text: format!(
                        "torque released where the bus answered; NOT released: {}",
                        failed.join("; ")
                    ),
                    reached_all: false,
                }
            }
        }
    }
}

/// [`apply_exit_policy`] on every bus, each for its servos (`split[b]`: map indices of
/// bus `b`'s), every bus tried whatever the others did; one report for all.
pub fn apply_exit_policy_on(
    buses: &mut [&mut Bus<'_>],
    split: &[Vec<usize>],
    rig: &Rig,
    on_exit: OnExit,
) -> ExitPolicyReport {
    let ids = rig.servo_ids();
    let reports: Vec<ExitPolicyReport> = buses
        .iter_mut()
        .zip(split)
        .map(|(bus, servos)| {
            let on_bus: Vec<ServoId> = servos.iter().filter_map(|&i| ids.get(i).copied()).collect();
            apply_exit_policy_to(&mut **bus, &on_bus, on_exit)
        })
        .collect();
    let reached_all = reports.iter().all(|r| r.reached_all);
    let text = match reports.as_slice() {
        [] => String::new(),
        [first, rest @ ..] if rest.iter().all(|r| r.text == first.text) => first.text.clone(),
        all => all
            .iter()
            .enumerate()
            .map(|(b, r)| format!("bus {}: {}", b + 1, r.text))
            .collect::<Vec<_>>()
            .join("; "),
    };
    ExitPolicyReport { text, reached_all }
}

/// How many times the exit policy goes over the servos that did not acknowledge.
pub const EXIT_POLICY_PASSES: usize = 3;
