#!/usr/bin/env bash
# Runs the main demo headless; extra arguments go to the demo.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup-env.sh"
cd "$root"
exec .venv/bin/cip-bt demo "$@"
