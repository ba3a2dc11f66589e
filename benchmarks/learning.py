"""Speed and agreement of the learning core, measured side by side in one run.

1. ``ActionModel.fit`` on two 10 s trials (500 steps, 10 components) against
   scikit-learn's ``GaussianMixture.fit`` alone on the same z-scored [n; X] data
   (target: at most 1.5x).
2. GMR over 500 steps against the ``gmr`` package conditioning step by step on the same
   mixture: speed-up and largest absolute difference (target: at most 1e-9).
3. ``AnomalyMonitor.update``: microseconds per call, all three modalities (target: at
   most 20 us).
4. The DTW used by ``align`` against dtw-python (symmetric1, Euclidean) on two
   500 x 15 sequences.

Times are medians of interleaved repeats, so both sides of a comparison see the same
machine load. BLAS and OpenMP run on one thread unless ``--threads 0`` keeps the
libraries' default: on small problems like these, extra threads add overhead, and on a
loaded machine they make every figure noisy. Run:
``PYTHONPATH=. python benchmarks/learning.py [--repeat N] [--threads N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import dtw as dtw_python
import gmr as gmr_package
import numpy as np
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_info, threadpool_limits

from cip_bt.learning import ActionModel, AnomalyMonitor, dtw_path, fit_time_gmm, gmr, synthetic
from cip_bt.learning.gmm import n_components_for, standardise, time_data


def median_seconds(functions: dict[str, Callable[[], object]], *, repeat: int) -> dict[str, float]:
    """Median wall time of each function, the functions run in turn ``repeat`` times."""
    times: dict[str, list[float]] = {name: [] for name in functions}
    for _ in range(repeat):
        for name, function in functions.items():
            start = time.perf_counter()
            function()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in times.items()}


def ten_second_trials() -> list[np.ndarray]:
    """A 500-step demonstration and a longer, warped robot repetition of it."""
    demonstration = synthetic.grasp_and_lift(seed=0, time_scale=499 / 300)
    repetition = synthetic.grasp_and_lift(seed=1000, time_scale=1.8, warp=0.2, offset=0.002)
    return [demonstration, repetition]


def bench_fit(trials: list[np.ndarray], *, repeat: int) -> ActionModel:
    model = ActionModel.fit(trials)
    data = time_data(model.trials)
    centre, scale = standardise(data, model.noise_floor)
    z = (data - centre) / scale
    k = n_components_for(model.n_steps, rate_hz=model.rate_hz, components_per_second=1.0)
    em = GaussianMixture(
        n_components=k, covariance_type="full", init_params="kmeans", random_state=0
    )
    t = median_seconds(
        {"fit": lambda: ActionModel.fit(trials), "em": lambda: em.fit(z)}, repeat=repeat
    )
    print(f"1. ActionModel.fit vs GaussianMixture.fit alone (2 trials, {model.n_steps} steps, "
          f"{k} components)")
    print(f"   ActionModel.fit       {t['fit'] * 1e3:8.1f} ms  (align + EM + GMR + thresholds)")
    print(f"   GaussianMixture.fit   {t['em'] * 1e3:8.1f} ms  ({em.n_iter_} EM iterations)")
    print(f"   ratio                 {t['fit'] / t['em']:8.2f} x   (target <= 1.5)")
    return model


def bench_gmr(model: ActionModel, *, repeat: int) -> None:
    k = n_components_for(model.n_steps, rate_hz=model.rate_hz, components_per_second=1.0)
    mixture = fit_time_gmm(model.trials, n_components=k, seed=0, std_floor=model.noise_floor)
    reference = gmr_package.GMM(
        n_components=mixture.n_components,
        priors=mixture.weights,
        means=mixture.means,
        covariances=mixture.covariances,
    )
    steps = np.arange(model.n_steps)

    def step_by_step() -> tuple[np.ndarray, np.ndarray]:
        mvns = [reference.condition([0], [float(t)]).to_mvn() for t in steps]
        return np.array([m.mean for m in mvns]), np.array([m.covariance for m in mvns])

    t = median_seconds({"ours": lambda: gmr(mixture, steps), "gmr": step_by_step}, repeat=repeat)
    mean, cov = gmr(mixture, steps)
    ref_mean, ref_cov = step_by_step()
    print(f"2. GMR over {len(steps)} steps vs the gmr package step by step (same mixture)")
    print(f"   cip_bt gmr            {t['ours'] * 1e3:8.2f} ms")
    print(f"   gmr package           {t['gmr'] * 1e3:8.2f} ms")
    print(f"   speed-up              {t['gmr'] / t['ours']:8.1f} x")
    print(f"   max |mean diff|       {np.abs(mean - ref_mean).max():8.1e}     (target <= 1e-9)")
    print(f"   max |cov diff|        {np.abs(cov - ref_cov).max():8.1e}     (target <= 1e-9)")


def bench_monitor(model: ActionModel, *, repeat: int) -> None:
    trial = synthetic.grasp_and_lift(seed=77, time_scale=499 / 300)[: model.n_steps]
    samples = list(trial)
    monitor = AnomalyMonitor(model)

    def one_pass() -> None:
        monitor.reset()
        update = monitor.update
        for t, x in enumerate(samples):
            update(t, x)

    seconds = median_seconds({"pass": one_pass}, repeat=repeat * 4)["pass"]
    assert monitor.anomaly is None, "the nominal trial must not fire"
    print("3. AnomalyMonitor.update, pose + wrench + gripper, nominal trial")
    print(f"   per call              {seconds / len(samples) * 1e6:8.1f} us   (target <= 20)")


def bench_dtw(*, repeat: int) -> None:
    rng = np.random.default_rng(0)
    a = np.cumsum(rng.normal(size=(500, 15)), axis=0)
    b = np.cumsum(rng.normal(size=(500, 15)), axis=0)

    def reference() -> object:
        return dtw_python.dtw(a, b, step_pattern=dtw_python.symmetric1)

    t = median_seconds({"ours": lambda: dtw_path(a, b), "dtw": reference}, repeat=repeat)
    ia, ib, cost = dtw_path(a, b)
    ref = reference()
    same_path = np.array_equal(ia, ref.index1) and np.array_equal(ib, ref.index2)
    print("4. DTW on two 500 x 15 sequences (exact, Euclidean, symmetric1, with path)")
    print(f"   cip_bt dtw_path       {t['ours'] * 1e3:8.2f} ms  (numpy anti-diagonals)")
    print(f"   dtw-python            {t['dtw'] * 1e3:8.2f} ms  (C core)")
    print(f"   ratio                 {t['ours'] / t['dtw']:8.2f} x")
    print(f"   same cost, same path  {cost == ref.distance} / {same_path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="interleaved repeats per figure")
    parser.add_argument(
        "--threads", type=int, default=1, help="BLAS/OpenMP threads; 0 keeps the default"
    )
    args = parser.parse_args()
    with threadpool_limits(limits=args.threads or None):
        threads = sorted({pool["num_threads"] for pool in threadpool_info()})
        print(f"learning benchmark: {os.cpu_count()} CPUs, BLAS/OpenMP threads {threads}, "
              f"median of {args.repeat} repeats")
        model = bench_fit(ten_second_trials(), repeat=args.repeat)
        bench_gmr(model, repeat=args.repeat)
        bench_monitor(model, repeat=args.repeat)
        bench_dtw(repeat=args.repeat)


if __name__ == "__main__":
    main()
