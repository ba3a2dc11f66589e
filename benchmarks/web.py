"""The web app's cost to the control loop, and what the page gets, beside the targets.

One run of the shipped box-sorting graph on ``wide-light`` (11.3 s simulated) at a time,
served as ``cip-bt run --web`` serves it (the camera's mirror process rendering all
along), alternately without a page and with the page open in headless Chromium:

* paced at real time (``--web-speed 1``): the real-time factor (target: at least 0.99,
  real time kept) and how many ticks came more than one period (20 ms) late;
* unpaced (``--web-speed 0``): the real-time factor the loop reaches, the headroom;
* with the page: its update rate and camera frame rate as the page itself counts them
  (``window.cipStats``; targets 10 per second each), the median of one-second samples.

Run: ``PYTHONPATH=. python benchmarks/web.py [--repeats N]`` (needs the web extra and
Debian's chromium and chromium-driver).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import web_page  # noqa: E402

from cip_bt.data import shipped_tree  # noqa: E402
from cip_bt.graph import TaskGraph  # noqa: E402
from cip_bt.sim import make_world  # noqa: E402
from cip_bt.task_tree import TaskTree  # noqa: E402
from cip_bt.teaching import execute  # noqa: E402
from cip_bt.web import WebBridge, WebOptions  # noqa: E402

CONDITION = "wide-light"


def _one_run(bridge: WebBridge, tree: TaskTree, speed: float) -> dict[str, float]:
    """One execution at ``speed``; its real-time factor and late ticks."""
    world = bridge.watched
    world.reset(CONDITION, 0)
    stamps: list[float] = []

    def stamp(_: object) -> None:
        stamps.append(time.perf_counter())

    world.observe(stamp)
    with world.paced(speed):
        started = time.perf_counter()
        execution = execute(tree, bridge.world)
        wall = time.perf_counter() - started
    world.unobserve(stamp)
    period = world.period
    late = sum(1 for k, t in enumerate(stamps) if t - stamps[0] - k * period > period)
    simulated = len(stamps) * period
    return {"rtf": simulated / wall, "late": late, "ticks": len(stamps),
            "success": float(execution.success)}


def _sample_page(driver, stop: threading.Event, out: list[tuple[float, float]]) -> None:
    time.sleep(1.5)  # the page's first rates count from its load
    while not stop.wait(1.0):
        stats = driver.execute_script("return window.cipStats")
        out.append((stats["updateRate"], stats["frameRate"]))


def measure(repeats: int) -> dict[str, list]:
    """Every figure of every repeat, keyed by what it is."""
    graph = TaskGraph.load(shipped_tree("box-sorting"))
    figures: dict[str, list] = {k: [] for k in (
        "paced", "paced page", "unpaced", "unpaced page", "updates", "frames")}
    with make_world("box-sorting", condition=CONDITION, seed=0) as world, \
            tempfile.TemporaryDirectory(prefix="cip-bt-bench-") as tmp:
        holder: list[TaskTree] = []
        bridge = WebBridge(world, mode="run", title="benchmark", tree=lambda: holder[0],
                           options=WebOptions(port=0, speed=1.0))
        tree = TaskTree(graph, bridge.world.robot)
        holder.append(tree)
        with bridge.serving(announce=lambda _: None) as url:
            driver = web_page.chromium(Path(tmp) / "profile")
            try:
                for _ in range(repeats):
                    figures["paced"].append(_one_run(bridge, tree, 1.0))
                    figures["unpaced"].append(_one_run(bridge, tree, 0.0))
                    driver.get(url)
                    web_page.wait_for(lambda: driver.execute_script(
                        "return window.cipStats.updates > 0"), what="the page")
                    stop, rates = threading.Event(), []
                    sampler = threading.Thread(target=_sample_page, args=(driver, stop, rates))
                    sampler.start()
                    figures["paced page"].append(_one_run(bridge, tree, 1.0))
                    stop.set()
                    sampler.join()
                    figures["updates"] += [u for u, _ in rates]
                    figures["frames"] += [f for _, f in rates]
                    figures["unpaced page"].append(_one_run(bridge, tree, 0.0))
                    driver.get("about:blank")
            finally:
                driver.quit()
        tree.close()
    return figures


def report(figures: dict[str, list]) -> None:
    """Print each figure beside its target."""
    def rtf(key: str) -> str:
        runs = figures[key]
        return (f"{min(r['rtf'] for r in runs):6.2f} (worst of {len(runs)}), "
                f"{max(r['late'] for r in runs):3d} of {runs[0]['ticks']} ticks late")

    print(f"box-sorting/{CONDITION}, {figures['paced'][0]['ticks'] / 50:.1f} s simulated per run")
    print(f"real-time factor, paced at 1x, no page    {rtf('paced')}   target >= 0.99")
    print(f"real-time factor, paced at 1x, page open  {rtf('paced page')}   target >= 0.99")
    print(f"real-time factor, unpaced, no page        {rtf('unpaced')}   (headroom)")
    print(f"real-time factor, unpaced, page open      {rtf('unpaced page')}   (headroom)")
    updates, frames = figures["updates"], figures["frames"]
    print(f"page updates per second                   {statistics.median(updates):6.1f} "
          f"(median of {len(updates)} s; min {min(updates):.1f})   target >= 10")
    print(f"page camera frames per second             {statistics.median(frames):6.1f} "
          f"(median of {len(frames)} s; min {min(frames):.1f})   target >= 10")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="runs of each kind (2)")
    report(measure(parser.parse_args().repeats))


if __name__ == "__main__":
    main()
