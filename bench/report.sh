#!/usr/bin/env bash
# The benchmark report in one command: `bench/report.sh > report.md`. Markdown goes to
# stdout, progress to stderr. A header names the machine and the date, then each section
# measures one part of the project; add a section as a function and list it in SECTIONS.
# Numbers are for comparing within one run (2 shared cores are noisy): nothing here fails
# on a slow machine.
set -euo pipefail
cd "$(dirname "$0")/.."

TARGET_DIR="${CARGO_TARGET_DIR:-target}"

header() {
    local cpu
    cpu="$(grep -m1 '^model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
    echo "# armature benchmarks"
    echo
    echo "- date: $(date -u +%Y-%m-%d)"
    echo "- CPU: ${cpu:-unknown} ($(nproc) cores)"
    echo "- rustc: $(rustc --version)"
    echo "- commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD 2>/dev/null || echo ' (with uncommitted changes)')"
    echo
}

# Runs a report binary over criterion's estimates, with the probe for interleaved times and
# callgrind counts when valgrind is installed.
report_with() {
    local probe=()
    if command -v valgrind >/dev/null; then
        probe=(--probe "$TARGET_DIR/release/probe")
    fi
    "$TARGET_DIR/release/$1" --criterion "$TARGET_DIR/criterion" "${probe[@]}"
    echo
}

# armature-core against the bare-matrix floor and the k crate: criterion times, then
# callgrind instruction counts of the same workloads (deterministic, unlike the times). The
# bench run also times the `reach` group that section_reach reports.
section_core() {
    cargo bench -p armature-bench --features bench --bench core >&2
    cargo build --release -p armature-bench --features bench --bins >&2
    report_with report
}

# armature-core's reach solver against k's Jacobian IK on the same arm and targets: success,
# criterion times (from section_core's bench run), the probe's interleaved times and
# instruction counts.
section_reach() {
    report_with reach
}

SECTIONS=(section_core section_reach)

header
for section in "${SECTIONS[@]}"; do
    "$section"
done
