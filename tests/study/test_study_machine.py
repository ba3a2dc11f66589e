"""What a job computes with: threads pinned, the environment recorded and compared."""

from __future__ import annotations

import os

from cip_bt.study.machine import (
    JOB_THREADS,
    WORKER_ENV,
    differences,
    environment,
    kernel_settings,
    pinned,
    worker_environment,
)


def test_a_job_runs_on_one_thread_of_every_library_and_says_so():
    with pinned():
        record = environment()
    assert record["libraries"], "numpy's BLAS at least is loaded"
    assert {lib["num_threads"] for lib in record["libraries"]} == {str(JOB_THREADS)}
    assert set(record["packages"]) >= {"numpy", "scipy", "scikit-learn", "pybullet"}
    assert record["numpy_simd"]["dispatched"] == [
        f for f in record["numpy_simd"]["dispatchable"] if f in record["numpy_simd"]["dispatched"]
    ]


def test_worker_processes_start_with_one_thread_and_the_variables_come_back(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    with worker_environment():
        assert {k: os.environ[k] for k in WORKER_ENV} == WORKER_ENV
    assert os.environ["OMP_NUM_THREADS"] == "7" and "MKL_NUM_THREADS" not in os.environ


def test_two_records_are_compared_line_by_line_and_name_their_kernels():
    a = {
        "python": "3.11.7",
        "packages": {"numpy": "2.4.6", "scipy": "1.17.1"},
        "libraries": [{"internal_api": "openblas", "architecture": "Haswell"}],
        "numpy_simd": {"dispatchable": ["X86_V3", "X86_V4"], "dispatched": ["X86_V3"]},
    }
    b = {**a, "packages": {"numpy": "2.3.0", "scipy": "1.17.1"}, "python": "3.12.1"}
    assert differences(a, a) == []
    assert differences(a, b) == ["packages numpy: 2.4.6 vs 2.3.0", "python: 3.11.7 vs 3.12.1"]
    assert kernel_settings(a) == {
        "OPENBLAS_CORETYPE": "Haswell",
        "NPY_DISABLE_CPU_FEATURES": "X86_V4",
    }
