"""Throughput of the simulated user study, and its speed-up from 1 to 2 worker processes.

Runs the same small set of programs (2 users, both tasks, all three methods, one
execution per condition) first on one worker, then on two, and prints task executions
per minute of wall time for each and the speed-up. The results of both runs are
compared: the study is deterministic whatever the number of workers.

Run: ``PYTHONPATH=. python benchmarks/study.py``
"""

from __future__ import annotations

import os
import time

from cip_bt.study import StudyConfig, executions_per_minute, jobs_for, run_jobs


def timed_run(jobs, workers: int):
    start = time.perf_counter()
    programs = run_jobs(jobs, workers=workers)
    return programs, time.perf_counter() - start


def strip(program) -> dict:
    data = program.to_dict()
    data.pop("seconds")
    return data


def main() -> None:
    config = StudyConfig(users=2, executions=1, seed=0)
    jobs = jobs_for(config)
    print(f"{len(jobs)} programs (users 2, tasks 2, methods 3, 1 execution per condition); "
          f"{os.cpu_count()} CPUs")
    one, one_s = timed_run(jobs, 1)
    two, two_s = timed_run(jobs, 2)
    runs = sum(p.runs for p in one)
    print(f"  1 worker : {one_s:6.1f} s, {executions_per_minute(one, one_s):6.1f} executions/min "
          f"({runs} task executions)")
    print(f"  2 workers: {two_s:6.1f} s, {executions_per_minute(two, two_s):6.1f} executions/min")
    print(f"  speed-up : {one_s / two_s:6.2f}x")
    same = [strip(a) for a in one] == [strip(b) for b in two]
    print(f"  same results with 1 and 2 workers: {same}")


if __name__ == "__main__":
    main()
