"""Where a study's jobs run: the campaign's order, retries and progress, on every backend."""

from __future__ import annotations

import functools
import json
import os
import socket
import sys

import pytest

from cip_bt.errors import BackendError
from cip_bt.study import (
    Job,
    ProgramResult,
    StudyConfig,
    WorkerDied,
    jobs_for,
    make_backend,
    run_campaign,
    run_program,
    run_study,
)
from cip_bt.study.backends import RAY_CONNECT_TIMEOUT_S, InProcess, LocalPool, probe_address

CONFIG = StudyConfig(users=2, executions=1, tasks=("reorientation",), methods=("CIP", "UIP"))


def _quick(job: Job) -> ProgramResult:
    """A stand-in program: no simulation, a result that names its job."""
    return ProgramResult(user=job.user, task=job.task, method=job.method, success=job.user == 0)


def _dies_once(job: Job, *, marker: str, victim: int, program=_quick) -> ProgramResult:
    """Kills its worker process the first time it runs user ``victim``'s job."""
    if job.user == victim:
        try:
            os.close(os.open(marker, os.O_CREAT | os.O_EXCL))
        except FileExistsError:
            pass  # the marker is there: this is the retry
        else:
            os._exit(3)
    return program(job)


class _FlakyBackend(InProcess):
    """In this process; the worker of each job in ``deaths`` "dies" that many times."""

    def __init__(self, deaths: dict[int, int]) -> None:
        super().__init__(program=_quick)
        self.deaths = dict(deaths)
        self.started: list[int] = []

    def result(self, handle):
        user = handle.job.user
        self.started.append(user)
        if self.deaths.get(user, 0) > 0:
            self.deaths[user] -= 1
            raise WorkerDied("its worker was killed")
        return super().result(handle)


def _key(program: ProgramResult) -> tuple:
    return (program.user, program.task, program.method)


def test_results_come_in_job_order_with_one_progress_line_each():
    jobs = jobs_for(CONFIG)
    lines: list[str] = []
    campaign = run_campaign(jobs, backend=_FlakyBackend({}), progress=lines.append)
    assert [_key(p) for p in campaign.programs] == [(j.user, j.task, j.method) for j in jobs]
    assert [line[:9] for line in lines] == ["[  1/4] u", "[  2/4] u", "[  3/4] u", "[  4/4] u"]
    assert (
        campaign.retried == [] and campaign.summary() == "4 jobs on local, 1 at once; none retried"
    )


def test_the_longest_jobs_start_first_and_results_still_come_in_job_order():
    config = StudyConfig(users=2, executions=1, methods=("SBP", "CIP"))
    jobs = jobs_for(config)
    started: list[tuple] = []

    def program(job):
        started.append((job.user, job.task, job.method))
        return _quick(job)

    campaign = run_campaign(jobs, backend=InProcess(program=program))
    slow = [(u, "contact-sorting", "CIP") for u in range(2)]
    assert started[:2] == slow and sorted(started) == sorted(_key(p) for p in campaign.programs)
    assert [_key(p) for p in campaign.programs] == [(j.user, j.task, j.method) for j in jobs]


def test_a_job_whose_worker_died_runs_again_and_the_campaign_says_so():
    jobs = jobs_for(CONFIG)
    backend = _FlakyBackend({1: 1})
    lines: list[str] = []
    campaign = run_campaign(jobs, backend=backend, progress=lines.append)
    assert [_key(p) for p in campaign.programs] == [(j.user, j.task, j.method) for j in jobs]
    assert backend.started.count(1) == 3  # two jobs of user 1, one of them twice
    (record,) = campaign.retried
    assert (record["user"], record["attempt"], record["reason"]) == (
        1,
        1,
        "its worker was killed",
    )
    assert jobs[record["job"]].user == 1
    assert sum(line.startswith("retrying user  1") for line in lines) == 1
    assert sum(line.startswith("[") for line in lines) == 4
    assert "1 retried after their worker died: user 1 reorientation" in campaign.summary()


def test_a_job_whose_worker_keeps_dying_stops_the_campaign_with_its_name():
    with pytest.raises(RuntimeError, match=r"user  0 reorientation .*died 3 times; giving up"):
        run_campaign(jobs_for(CONFIG), backend=_FlakyBackend({0: 5}), retries=2)


def test_backends_are_named_and_bad_choices_refused():
    assert isinstance(make_backend("local", workers=1), InProcess)
    pool = make_backend("local", workers=2)
    assert isinstance(pool, LocalPool) and pool.workers == 2
    assert make_backend("ray", workers=3, address="auto").name == "ray"
    with pytest.raises(ValueError, match="unknown backend 'dask'; valid: local, ray"):
        make_backend("dask")
    with pytest.raises(ValueError, match="an address is for the ray backend"):
        make_backend("local", address="10.0.0.1:6379")


def test_a_missing_ray_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'cip-bt\[ray\]'"):
        with make_backend("ray"):
            pass


def test_a_ray_address_that_does_not_answer_is_a_clear_error_at_once():
    pytest.importorskip("ray")
    with socket.socket() as closed:
        closed.bind(("127.0.0.1", 0))  # a port nothing listens on
        port = closed.getsockname()[1]
    with pytest.raises(BackendError, match=rf"no Ray cluster answers at 127\.0\.0\.1:{port}: "):
        with make_backend("ray", address=f"127.0.0.1:{port}"):
            pass
    with pytest.raises(BackendError, match=r"ray://127\.0\.0\.1:1: .*RAY_CONNECT_TIMEOUT_S"):
        with make_backend("ray", address="ray://127.0.0.1:1"):
            pass
    assert RAY_CONNECT_TIMEOUT_S == 10.0


def test_the_probe_waits_for_a_silent_address_only_as_long_as_its_timeout(monkeypatch):
    asked = []

    def silent(address, timeout):
        asked.append((address, timeout))
        raise TimeoutError("timed out")

    monkeypatch.setattr(socket, "create_connection", silent)
    with pytest.raises(BackendError, match=r"at \[::1\]:6379: no answer within 0\.2 s"):
        probe_address("[::1]:6379", timeout_s=0.2)
    assert asked == [(("::1", 6379), 0.2)]
    probe_address("auto", timeout_s=0.2)  # no port: Ray's to find
    assert len(asked) == 1


def test_the_local_pool_runs_again_a_job_whose_worker_process_died(tmp_path):
    jobs = jobs_for(CONFIG)
    program = functools.partial(_dies_once, marker=str(tmp_path / "died"), victim=1)
    campaign = run_campaign(jobs, backend=LocalPool(workers=2, program=program))
    assert (tmp_path / "died").exists()
    assert campaign.programs == [_quick(job) for job in jobs]
    assert 1 in {r["user"] for r in campaign.retried}
    assert all("a worker process died" in r["reason"] for r in campaign.retried)


# --- the real study on Ray: a local instance with two CPUs ------------------------------

TINY = StudyConfig(
    users=1, executions=1, seed=4, workers=2, tasks=("reorientation",), methods=("CIP", "UIP")
)


def _plain(out) -> dict:
    """results.json without its wall times, which no two runs share."""
    data = json.loads((out / "results.json").read_text())
    data.pop("wall_time_s")
    for program in data["programs"]:
        program.pop("seconds")
    return data


@pytest.fixture(scope="module")
def local_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    run_study(TINY, out=out)
    return _plain(out)


@pytest.fixture(scope="module")
def ray_instance():
    ray = pytest.importorskip("ray")
    # workers at niceness 0, as the backend starts its own instance (Ray's default is 15)
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        _system_config={"worker_niceness": 0},
    )
    # the test's programs are pickled whole: Ray's workers cannot import this module
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    yield ray
    ray.shutdown()


@pytest.mark.slow
def test_ray_gives_the_same_results_json_as_local_processes(local_results, ray_instance, tmp_path):
    lines: list[str] = []
    result = run_study(
        TINY, out=tmp_path, backend=make_backend("ray", workers=2), progress=lines.append
    )
    assert _plain(tmp_path) == local_results
    assert [line[:7] for line in lines] == ["[  1/2]", "[  2/2]"]
    campaign = json.loads((tmp_path / "campaign.json").read_text())
    assert (campaign["backend"], campaign["workers"], campaign["retried"]) == ("ray", 2, [])
    assert result.campaign.backend == "ray"


@pytest.mark.slow
def test_ray_runs_again_a_job_whose_worker_died_and_the_results_are_the_same(
    local_results, ray_instance, tmp_path
):
    program = functools.partial(
        _dies_once, marker=str(tmp_path / "died"), victim=0, program=run_program
    )
    # the marker makes only the first CIP or UIP attempt of user 0 die
    backend = make_backend("ray", workers=2, program=program)
    lines: list[str] = []
    run_study(TINY, out=tmp_path / "out", backend=backend, progress=lines.append)
    assert (tmp_path / "died").exists()
    assert _plain(tmp_path / "out") == local_results
    campaign = json.loads((tmp_path / "out" / "campaign.json").read_text())
    (record,) = campaign["retried"]
    assert record["user"] == 0 and "WorkerCrashedError" in record["reason"]
    assert any(line.startswith("retrying user  0 reorientation") for line in lines)


def _fails(job: Job, *, pid_file: str) -> ProgramResult:
    """User 1 sleeps long; user 0 fails once user 1's worker is busy."""
    import time

    if job.user == 1:
        with open(pid_file, "w") as stream:
            stream.write(str(os.getpid()))
        time.sleep(5)  # held the campaign, were the pool waited for
        open(pid_file + ".done", "w").close()
    while not os.path.exists(pid_file):
        time.sleep(0.05)
    raise ValueError(f"no program for {job.describe()}")


def test_an_error_in_a_job_reaches_the_caller_and_ends_the_other_workers(tmp_path):
    jobs = jobs_for(StudyConfig(users=2, executions=1, tasks=("reorientation",), methods=("CIP",)))
    program = functools.partial(_fails, pid_file=str(tmp_path / "pid"))
    with pytest.raises(ValueError, match="no program for user  0 reorientation"):
        run_campaign(jobs, backend=LocalPool(workers=2, program=program))
    with pytest.raises(ProcessLookupError):  # the sleeping worker was ended, not waited for
        os.kill(int((tmp_path / "pid").read_text()), 0)
    assert not (tmp_path / "pid.done").exists()
