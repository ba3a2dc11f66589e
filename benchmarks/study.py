"""Throughput of the simulated user study: 1 and 2 workers, local processes and Ray.

Runs the same programs four times, side by side in one run: on 1 and 2 local worker
processes and on 1 and 2 Ray workers (a local Ray instance with 2 CPUs, started once;
its start-up is timed apart). Prints for each the wall time and task executions per
minute per worker, then every figure beside its target: the speed-up from 1 to 2
workers, Ray against local processes, the default study's wall time on 2 workers
(measured with --full, otherwise projected from the executions per minute, and from the
workers' CPU time, which other load on the machine hardly changes), and whether all
four gave the same results.

By default a small set of programs (1 user, both tasks, all three methods, one
execution per condition); ``--full`` runs the default study (21 users, 5 executions)
and so takes hours on one worker; ``--workers 2`` keeps only the 2-worker runs.

Run: ``PYTHONPATH=. python benchmarks/study.py [--users N] [--executions K] [--full]``
"""

from __future__ import annotations

import argparse
import os
import time

from cip_bt.study import StudyConfig, jobs_for, make_backend, run_campaign, run_program

DEFAULT_EXECUTIONS = 1554
"""Task executions of the default study (seed 0), as its results.json counts them."""
TARGET_FULL_S = 600.0
"""The default study on 2 cores, at most [s]."""
TARGET_SPEEDUP = 1.8
"""2 workers against 1 on 2 otherwise idle cores, at least."""
TARGET_RAY = 1.1
"""Ray's wall time against local processes with as many workers, at most."""


def strip(program) -> dict:
    """A program's result without its wall time."""
    data = program.to_dict()
    data.pop("seconds")
    return data


def cpu_timed(job):
    """run_program, with the CPU time of the job's process (not part of its results)."""
    start = time.process_time()
    result = run_program(job)
    result.cpu_seconds = time.process_time() - start
    return result


def timed(jobs, name: str, workers: int):
    """The campaign, its wall time and executions per minute per worker: of wall time
    (what other load on the machine slows) and of the workers' CPU time (what an idle
    core would give)."""
    backend = make_backend(name, workers=workers, program=cpu_timed)
    campaign = run_campaign(jobs, backend=backend)
    runs = sum(p.runs for p in campaign.programs)
    cpu = sum(p.cpu_seconds for p in campaign.programs)
    per_worker = runs / campaign.seconds * 60.0 / backend.workers
    retried = f", {len(campaign.retried)} retried" if campaign.retried else ""
    print(
        f"  {backend.name:5s} {backend.workers} worker(s): {campaign.seconds:7.1f} s, "
        f"{per_worker:6.1f} executions/min per worker; CPU {cpu:6.1f} s, "
        f"{runs / cpu * 60:6.1f} executions per CPU-minute ({runs} executions{retried})",
        flush=True,
    )
    return campaign


def start_ray():
    """A local Ray instance with 2 CPUs, workers at niceness 0; its start-up time."""
    import ray

    start = time.perf_counter()
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        _system_config={"worker_niceness": 0},
    )
    return ray, time.perf_counter() - start


def line(name: str, value: str, target: str, ok: bool) -> None:
    print(f"  {name:44s} {value:>12s}   target {target:10s} {'ok' if ok else 'MISSED'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--users", type=int, default=1)
    parser.add_argument("--executions", type=int, default=1)
    parser.add_argument("--full", action="store_true", help="the default study (21 users, 5)")
    parser.add_argument("--workers", type=int, choices=(1, 2), nargs="*", default=[1, 2])
    args = parser.parse_args()
    users, executions = (21, 5) if args.full else (args.users, args.executions)
    jobs = jobs_for(StudyConfig(users=users, executions=executions, seed=0))
    load = os.getloadavg()[0]
    print(
        f"{len(jobs)} programs (users {users}, tasks 2, methods 3, {executions} execution(s) "
        f"per condition); {os.cpu_count()} CPUs, load average {load:.1f} at the start",
        flush=True,
    )
    runs = {}
    for workers in args.workers:
        runs[("local", workers)] = timed(jobs, "local", workers)
    ray, startup = start_ray()
    print(f"  ray start-up (2 CPUs): {startup:.1f} s (not in the figures)")
    try:
        for workers in args.workers:
            runs[("ray", workers)] = timed(jobs, "ray", workers)
    finally:
        ray.shutdown()
    print(f"figures (load average {os.getloadavg()[0]:.1f} at the end):")
    for name in ("local", "ray"):
        if 1 in args.workers and 2 in args.workers:
            speedup = runs[(name, 1)].seconds / runs[(name, 2)].seconds
            line(
                f"speed-up 1 -> 2 workers, {name}",
                f"{speedup:.2f}x",
                f">= {TARGET_SPEEDUP}x",
                speedup >= TARGET_SPEEDUP,
            )
    for workers in args.workers:
        ratio = runs[("ray", workers)].seconds / runs[("local", workers)].seconds
        line(
            f"ray / local wall time, {workers} worker(s)",
            f"{ratio:.2f}x",
            f"<= {TARGET_RAY}x",
            ratio <= TARGET_RAY,
        )
    if 2 in args.workers:
        two = runs[("local", 2)]
        if args.full:
            name, full = "default study, 2 local workers", two.seconds
        else:
            per_s = sum(p.runs for p in two.programs) / two.seconds
            name, full = "default study projected, 2 local workers", DEFAULT_EXECUTIONS / per_s
        line(
            name, f"{full / 60:.1f} min", f"<= {TARGET_FULL_S / 60:.0f} min", full <= TARGET_FULL_S
        )
        cpu = sum(p.cpu_seconds for p in two.programs) / sum(p.runs for p in two.programs)
        idle = DEFAULT_EXECUTIONS * cpu / 2
        target = f"<= {TARGET_FULL_S / 60:.0f} min"
        line(
            "default study on 2 idle cores, from CPU time",
            f"{idle / 60:.1f} min",
            target,
            idle <= TARGET_FULL_S,
        )
    first, *others = runs.values()
    same = all([strip(p) for p in c.programs] == [strip(p) for p in first.programs] for c in others)
    line("same results on every backend and worker count", "yes" if same else "NO", "yes", same)


if __name__ == "__main__":
    main()
