"""What a study's numbers depend on besides its seeds: the machine, pinned where it can be.

A job is seeded from the study seed, the user and the task alone (:mod:`~cip_bt.study.jobs`),
so on one machine it gives bitwise the same result on every backend. On another machine
the same seeds give the same numbers only if every floating-point operation rounds the
same way, and three things can change that:

* **threads**: BLAS (OpenBLAS, MKL) and OpenMP (scikit-learn's k-means) split work over
  threads, and a sum taken in another order rounds otherwise. Pinned: every job runs
  with :data:`JOB_THREADS` thread per library (:func:`pinned`, threadpoolctl), and the
  worker processes start with :data:`WORKER_ENV` in their environment, so that a library
  that reads its thread count when it loads reads one (a forked worker inherits the
  libraries its parent loaded; threadpoolctl limits those).
* **kernels**: OpenBLAS picks its kernels for the CPU it finds (its core type: Haswell,
  SkylakeX, Zen, ...) and numpy dispatches its loops to the SIMD extensions the CPU has
  (X86_V3 is AVX2, X86_V4 AVX-512): other instructions, other roundings. Recorded, not
  pinned: a library chooses them when it loads, before a study starts.
  ``OPENBLAS_CORETYPE`` and ``NPY_DISABLE_CPU_FEATURES``, set before ``cip-bt`` starts,
  choose them (:data:`KERNEL_KNOBS`; :func:`kernel_settings` names the values that give
  the kernels of a record, on a CPU that has them).
* **versions**: numpy, scipy, scikit-learn, PyBullet and the Python they run on; a new
  release may compute a result another way. Recorded (:data:`PACKAGES`).

The study amplifies a difference in the last bit: DTW's warping path, k-means' first
assignment, a contact in the physics and a threshold crossed are decisions, and a
decision taken the other way changes every number after it. A program can then end
alike (the same outcome) with other encodings. :func:`environment` is what results.json
records of each worker; ``cip-bt study --check`` reruns programs and compares.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.metadata
import os
import platform
from collections.abc import Iterator
from typing import Any

JOB_THREADS = 1
"""BLAS and OpenMP threads of every job (one process per job runs the whole program)."""
WORKER_ENV = {
    "OMP_NUM_THREADS": str(JOB_THREADS),
    "OPENBLAS_NUM_THREADS": str(JOB_THREADS),
    "MKL_NUM_THREADS": str(JOB_THREADS),
}
"""The environment every worker process starts with: thread counts read at load time."""
KERNEL_KNOBS = ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES")
"""Environment variables that choose the kernels, recorded as the worker saw them."""
PACKAGES = ("numpy", "scipy", "scikit-learn", "pybullet", "py_trees", "threadpoolctl")
"""The distributions whose versions a study records."""


@functools.cache
def _controller() -> Any:
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()  # finding the loaded libraries takes a while; once


@contextlib.contextmanager
def pinned() -> Iterator[None]:
    """Run the body with :data:`JOB_THREADS` BLAS and OpenMP thread(s)."""
    with _controller().limit(limits=JOB_THREADS):
        yield


@contextlib.contextmanager
def worker_environment() -> Iterator[None]:
    """:data:`WORKER_ENV` in ``os.environ`` for the body (worker processes started then
    inherit it); the variables are restored afterwards."""
    saved = {name: os.environ.get(name) for name in WORKER_ENV}
    os.environ.update(WORKER_ENV)
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _simd() -> dict[str, Any]:
    """numpy's SIMD targets: the baseline it was built for, those it can dispatch to, and
    those it does on this CPU."""
    import importlib

    try:
        umath = importlib.import_module("numpy._core._multiarray_umath")
    except ImportError:  # numpy before 2.0
        umath = importlib.import_module("numpy.core._multiarray_umath")
    features = getattr(umath, "__cpu_features__", {})
    dispatchable = list(getattr(umath, "__cpu_dispatch__", []))
    return {
        "baseline": list(getattr(umath, "__cpu_baseline__", [])),
        "dispatchable": dispatchable,
        "dispatched": [f for f in dispatchable if features.get(f)],
    }


def environment() -> dict[str, Any]:
    """What this process computes with: versions, BLAS and OpenMP libraries (with their
    kernels and current thread counts), numpy's SIMD targets, the kernel knobs."""
    import sys

    libraries = sorted(
        (
            {
                key: str(info.get(key))
                for key in ("internal_api", "version", "architecture", "num_threads")
                if info.get(key) is not None
            }
            for info in _controller().info()
        ),
        key=lambda entry: sorted(entry.items()),
    )
    return {
        "python": platform.python_version(),
        "implementation": sys.implementation.name,
        "platform": f"{platform.system()} {platform.machine()}",
        "packages": {name: _version(name) for name in PACKAGES},
        "libraries": libraries,
        "numpy_simd": _simd(),
        "knobs": {name: os.environ[name] for name in KERNEL_KNOBS if name in os.environ},
    }


def differences(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """What differs between two :func:`environment` records, one line each."""
    out = []
    for key in sorted(set(a) | set(b)):
        left, right = a.get(key), b.get(key)
        if isinstance(left, dict) and isinstance(right, dict):
            for sub in sorted(set(left) | set(right)):
                if left.get(sub) != right.get(sub):
                    out.append(f"{key} {sub}: {left.get(sub)} vs {right.get(sub)}")
        elif left != right:
            out.append(f"{key}: {left} vs {right}")
    return out


def kernel_settings(record: dict[str, Any]) -> dict[str, str]:
    """The environment variables that would choose the kernels ``record`` ran with."""
    out = {}
    cores = {lib.get("architecture") for lib in record.get("libraries", [])}
    cores.discard(None)
    if len(cores) == 1:
        out["OPENBLAS_CORETYPE"] = cores.pop()
    simd = record.get("numpy_simd", {})
    if "dispatched" in simd:
        # disabling a target this CPU lacks is harmless: the list fits every machine
        off = [f for f in simd.get("dispatchable", []) if f not in simd["dispatched"]]
        out["NPY_DISABLE_CPU_FEATURES"] = " ".join(off)
    return out
