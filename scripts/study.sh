#!/usr/bin/env bash
# Runs the whole study from a fresh clone: the default study, its variants and its sweeps,
# one after another, into $STUDY_OUT (default out/study), then writes its report.md again
# with all of them (docs/study's report names the parts its folder does not hold).
# Arguments (e.g. --workers 2) go to every run. $CIP_BT names an installed cip-bt to run
# instead of setting up .venv.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
if [ -z "${CIP_BT:-}" ]; then
    "$root/scripts/setup-env.sh"
    CIP_BT=.venv/bin/cip-bt
fi
out="${STUDY_OUT:-out/study}"
study() { $CIP_BT study "$@"; }
# the default study (equal budgets), then the paper's protocols for all three methods
study --out "$out" "$@"
study --protocol paper --out "$out/variants/paper" "$@"
# the sweeps and the smaller variants with as many users as docs/study's were run with
study --sweep uip-belief --users 10 --out "$out/sweeps/uip-belief" "$@"
study --sweep sbp-timeout --users 5 --out "$out/sweeps/sbp-timeout" "$@"
# exclude-visited changes only SBP's
study --exclude-visited --methods SBP --out "$out/variants/sbp-exclude-visited" "$@"
for sweep in cip-e cip-alpha turn uip-press; do
    study --sweep "$sweep" --users 3 --out "$out/sweeps/$sweep" "$@"
done
for sweep in sbp-floor sbp-spacing; do
    study --sweep "$sweep" --users 5 --out "$out/sweeps/$sweep" "$@"
done
study --floors off --users 7 --out "$out/variants/floors-off" "$@"
# three times the paper's participants under the paper's protocols; its first 21 users
# are the paper variant's
study --protocol paper --users 63 --out "$out/variants/paper-63" "$@"
study --report "$out"
