"""The running belt, unattended: each figure of the conveyor experiment beside its target.

One run of :func:`cip_bt.conveyor.run_conveyor` (seed 0, 10 parts a shift, the operator
under hold coming :data:`~cip_bt.conveyor.cell.OPERATOR_S` after the robot stops): a
shift under hold and under reject-and-continue with the one-demonstration graph, each
shift's inbox answered later, a new shift with other parts and what it taught. The
targets are what the feature promises:

* before the inbox is answered, reject-and-continue keeps most parts (sorted or in the
  reject tray: at least 80 %, none lost), while hold loses the parts the feeder sends
  while the robot stands (at least one lost);
* questions about one situation are grouped (no more groups than questions), and the
  inbox is cleared (no question left open);
* after its inbox is answered, a new shift under reject-and-continue (whose shift saw
  every condition) asks nothing and loses nothing; under hold, whose shift lost parts it
  never saw and so could not ask about, it loses fewer than before; either sorts at
  least as many parts per minute as before;
* no command ever follows a fired monitor without a policy saying so (safety events 0).

Run: ``PYTHONPATH=. python benchmarks/conveyor.py [--parts N] [--seed N] [--operator-s S]``
"""

from __future__ import annotations

import argparse
import time

from cip_bt.conveyor import OPERATOR_S, PARTS, run_conveyor
from cip_bt.conveyor.experiment import ConveyorResult, PolicyRun

Check = tuple[str, object, str, bool]


def _checks(result: ConveyorResult) -> list[Check]:
    """Every figure, what it is held to, and whether it meets it."""
    hold, reject = result.runs["hold"], result.runs["reject"]
    kept = reject.before.counts["sorted"] + reject.before.counts["rejected"]
    share = kept / reject.before.parts
    rows: list[Check] = [
        ("reject, before: parts kept (sorted + rejected)", f"{100 * share:.0f} %", ">= 80 %",
         share >= 0.8),
        ("reject, before: parts lost", reject.before.counts["lost"], "0",
         reject.before.counts["lost"] == 0),
        ("hold, before: parts lost", hold.before.counts["lost"], ">= 1",
         hold.before.counts["lost"] >= 1),
    ]
    for name, run in result.runs.items():
        rows += [
            (f"{name}, before: questions asked / situations",
             f"{len(run.before.questions)} / {run.groups}", "situations <= questions",
             run.groups <= len(run.before.questions)),
            (f"{name}: questions left open after answering", _left_open(run), "0",
             _left_open(run) == 0),
            (f"{name}: time to clear the inbox [s simulated]",
             f"{run.clearing.ticks / 50.0:.0f}", "reported", True),
            *_after(name, run),
            (f"{name}: sorted per minute, before -> after",
             f"{run.before.per_minute:.2f} -> {run.after.per_minute:.2f}", "after >= before",
             run.after.per_minute >= run.before.per_minute),
            (f"{name}: safety events (both shifts)",
             run.before.safety_events + run.after.safety_events, "0",
             run.before.safety_events + run.after.safety_events == 0),
        ]
    return rows


def _left_open(run: PolicyRun) -> int:
    """Questions still open once the inbox was answered (the new shift's own aside)."""
    return sum(q.id not in run.after.questions for q in run.inbox.open())


def _after(name: str, run: PolicyRun) -> list[Check]:
    """The new shift's losses and questions, against what its inbox could teach."""
    lost, asked = run.after.counts["lost"], len(run.after.questions)
    if name == "reject":
        return [(f"{name}, after: parts lost", lost, "0", lost == 0),
                (f"{name}, after: questions asked", asked, "0", asked == 0)]
    before = run.before.counts["lost"]
    return [(f"{name}, after: parts lost", lost, f"< {before} (before)", lost < before),
            (f"{name}, after: questions asked", asked, "reported", True)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", type=int, default=PARTS)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--operator-s", type=float, default=OPERATOR_S,
                        help="under hold, when an operator comes to the stopped robot [s]")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    result = run_conveyor(seed=args.seed, parts=args.parts, operator_s=args.operator_s,
                          echo=None)
    seconds = time.perf_counter() - started
    print(f"conveyor, seed {args.seed}, {args.parts} parts a shift, operator after "
          f"{args.operator_s:g} s under hold: {seconds:.0f} s wall")
    print(f"  {'figure':52s} {'value':>16s}   {'target':24s} met")
    checks = _checks(result)
    for label, value, target, met in checks:
        print(f"  {label:52s} {value!s:>16s}   {target:24s} {'yes' if met else 'NO'}")
    missed = sum(not met for *_, met in checks)
    print(f"  {len(checks) - missed} of {len(checks)} targets met")
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
