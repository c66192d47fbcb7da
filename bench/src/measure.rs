//! Reading measurements back (feature `bench`): criterion's medians from its
//! `estimates.json`, the probe's least batch time, and callgrind's instruction count of a
//! probe workload as the difference of N and 2N runs (set-up and start-up cancel out). The
//! report binaries share them.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// Criterion's median for benchmark `id` (`group/function`) under `criterion`, ns.
pub fn median_ns(criterion: &Path, id: &str) -> Option<f64> {
    let path = criterion.join(id).join("new").join("estimates.json");
    let text = std::fs::read_to_string(&path).ok()?;
    let v: Value = serde_json::from_str(&text).ok()?;
    v["median"]["point_estimate"].as_f64()
}

/// `probe ID ITERATIONS --time`: the least batch time of the workload, ns a run.
pub fn probe_time(probe: &Path, id: &str, iterations: u64) -> Option<f64> {
    Command::new(probe)
        .arg(id)
        .arg(iterations.to_string())
        .arg("--time")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout)
                .trim()
                .parse::<f64>()
                .ok()
        })
}

/// Instructions callgrind counts over a whole probe run of `id`.
pub fn collected(probe: &Path, id: &str, iterations: u64) -> Option<u64> {
    let out = Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(probe)
        .arg(id)
        .arg(iterations.to_string())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    // callgrind's summary line: "==PID== Collected : 12345".
    String::from_utf8_lossy(&out.stderr)
        .lines()
        .find_map(|l| {
            l.split_once("Collected :")
                .map(|(_, n)| n.trim().parse().ok())
        })
        .flatten()
}

/// Instructions of one run of `id`: the difference of N and 2N runs over N.
pub fn instructions(probe: &Path, id: &str, iterations: u64) -> Option<f64> {
    eprintln!("report: callgrind {id}");
    let once = collected(probe, id, iterations)?;
    let twice = collected(probe, id, 2 * iterations)?;
    Some(twice.checked_sub(once)? as f64 / iterations as f64)
}
