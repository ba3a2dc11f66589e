#!/usr/bin/env bash
# Re-makes what docs/vision.md shows: the colour-sorting demo's transcript and pictures,
# its evaluation, the feature's spread and the camera's benchmark (docs/vision/).
# Arguments (e.g. --workers 2) go to the evaluation; CIP_BT_BIN names another venv's bin.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -z "${CIP_BT_BIN:-}" ]; then "$root/scripts/setup-env.sh"; fi
bin="${CIP_BT_BIN:-.venv/bin}"
cd "$root"
out=docs/vision
demo=out/vision-demo
mkdir -p "$out"
# PyBullet prints its build time on start; the transcript keeps what the demo says
"$bin/python" -m cip_bt.cli demo --scene colour-sorting --out "$demo" \
  | grep -v '^pybullet build time' > "$out/transcript.txt"
cp "$demo"/plots/{camera_views,tells_apart,anomaly_1_s1_vision,action_s2}.png "$out/"
cp "$demo/task_graph.png" "$out/task_graph.png"
"$bin/python" -m cip_bt.cli evaluate --tree colour-sorting --out "$out/evaluation" "$@"
"$bin/python" -m cip_bt.sim.vision_spread | grep -v '^pybullet build time' > "$out/spread.txt"
PYTHONPATH=. "$bin/python" benchmarks/vision.py --repeats 7 | grep -v '^pybullet build time' \
  > "$out/benchmark.txt"
"$bin/python" scripts/fill_vision_docs.py
