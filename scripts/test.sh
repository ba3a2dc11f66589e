#!/usr/bin/env bash
# Runs the test suite on all cores; extra arguments go to pytest
# (for example: scripts/test.sh -m "not slow").
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup-env.sh"
cd "$root"
exec .venv/bin/python -m pytest -n "${CIP_BT_WORKERS:-auto}" "$@"
