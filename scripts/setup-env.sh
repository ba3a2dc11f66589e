#!/usr/bin/env bash
# Creates .venv and installs cip_bt with its dev, hdf5, btcpp, ray and web extras, and robomimic with
# a CPU-only torch (the robomimic extra's test and example); installs Debian's graphviz when the
# `dot` binary is missing, and chromium with chromium-driver (the browser tests of the web app)
# when they are. Re-running is cheap: pip runs only when pyproject.toml or this script changed
# since the last install.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

if ! command -v dot >/dev/null 2>&1; then
    if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
        echo "setup: installing graphviz (for the dot binary)" >&2
        apt-get install -y -qq graphviz >/dev/null 2>&1 \
            || { apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq graphviz >/dev/null 2>&1; } \
            || echo "setup: could not install graphviz; pictures will be written as .dot only" >&2
    else
        echo "setup: 'dot' not found; install graphviz to get .svg/.png pictures" >&2
    fi
fi

if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then
    if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
        echo "setup: installing chromium and chromium-driver (for the browser tests)" >&2
        apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1 \
            || { apt-get update -qq >/dev/null 2>&1 \
                 && apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1; } \
            || echo "setup: could not install chromium; the browser tests will be skipped" >&2
    else
        echo "setup: chromium or chromedriver not found; the browser tests will be skipped" >&2
    fi
fi

python="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    echo "setup: creating .venv" >&2
    "$python" -m venv .venv
fi
stamp=.venv/.cip_bt-installed
want="$(cat pyproject.toml "${BASH_SOURCE[0]}" | sha256sum | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "setup: installing cip_bt and its dependencies into .venv" >&2
    .venv/bin/python -m pip install -q -e '.[dev,hdf5,btcpp,ray,web]'
    # robomimic pinned the way its extra documents: torch first, pinned, so that pip keeps the CPU
    # build; robomimic and torchvision without their dependencies (tensorboard, egl_probe and a
    # CUDA torch are not needed to read datasets and train on the CPU), then what they import.
    echo "setup: installing robomimic 0.3.0 with a CPU torch into .venv" >&2
    .venv/bin/python -m pip install -q torch==2.13.0
    .venv/bin/python -m pip install -q --no-deps robomimic==0.3.0 torchvision==0.28.0
    .venv/bin/python -m pip install -q tqdm termcolor six psutil imageio
    echo "$want" > "$stamp"
fi
