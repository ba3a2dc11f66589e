#!/usr/bin/env bash
# Runs what docs/study holds, from a fresh clone: the default study, its variants and its
# sweeps, one after another, into $STUDY_OUT (default out/study), then writes its report.md
# again with all of them. Arguments (e.g. --workers 2) go to every run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup-env.sh"
cd "$root"
out="${STUDY_OUT:-out/study}"
study() { .venv/bin/cip-bt study "$@"; }
study --out "$out" "$@"
study --floors off --out "$out/variants/floors-off" "$@"
# the paper's protocols change only SBP's and UIP's; exclude-visited only SBP's
study --protocol paper --methods SBP,UIP --out "$out/variants/paper" "$@"
study --exclude-visited --methods SBP --out "$out/variants/sbp-exclude-visited" "$@"
# the sweeps with as many users as docs/study's were run with
study --sweep uip-press --users 3 --out "$out/sweeps/uip-press" "$@"
for sweep in sbp-floor sbp-spacing; do
    study --sweep "$sweep" --users 5 --out "$out/sweeps/$sweep" "$@"
done
for sweep in turn cip-e cip-alpha; do
    study --sweep "$sweep" --users 3 --out "$out/sweeps/$sweep" "$@"
done
study --report "$out"
