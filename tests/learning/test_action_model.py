"""ActionModel: encoding, distances, regularisation, split, refine, persistence, errors."""

from __future__ import annotations

import io

import numpy as np
import pytest

from cip_bt import state
from cip_bt.learning import (
    DEFAULT_NOISE_FLOOR,
    MIN_THRESHOLDS,
    ActionModel,
    AnomalyMonitor,
    synthetic,
)
from cip_bt.learning.gmm import fit_time_gmm, gmr

FZ = state.FORCE.start + 2
NAMES = tuple(state.MODALITIES)


def run(model: ActionModel, trial: np.ndarray, **kwargs):
    monitor = AnomalyMonitor(model, **kwargs)
    for t, x in enumerate(trial[: model.n_steps]):
        monitor.update(t, x)
    return monitor.anomaly


def test_fit_shapes_and_mean_quaternions(lift_model, lift_trials):
    n = len(lift_trials[0])
    assert lift_model.n_steps == n
    assert lift_model.mean.shape == (n, 15)
    assert lift_model.cov.shape == (n, 15, 15)
    assert lift_model.whitening.shape == (n, 15, 15)
    assert [t.shape for t in lift_model.trials] == [(n, 15)] * 2
    assert set(lift_model.thresholds) == set(NAMES)
    q = lift_model.mean[:, state.ORIENTATION]
    assert np.linalg.norm(q, axis=1) == pytest.approx(np.ones(n), abs=1e-12)
    assert np.sum(q[1:] * q[:-1], axis=1).min() > 0.99
    # GMR smooths with one component per second, but stays well inside the band.
    average = np.mean(lift_model.trials, axis=0)
    assert np.abs(lift_model.mean[:, :3] - average[:, :3]).max() < 0.02
    assert (np.abs(lift_model.mean - average) / lift_model.std).max() < 3.0
    assert np.abs(lift_model.mean[-20:, FZ] - average[-20:, FZ]).max() < 0.2


def test_cov_is_gmr_plus_noise_floor(lift_model):
    k = round(lift_model.n_steps / state.CONTROL_RATE_HZ)
    mixture = fit_time_gmm(lift_model.trials, n_components=k, seed=0, std_floor=DEFAULT_NOISE_FLOOR)
    _, cov = gmr(mixture, np.arange(lift_model.n_steps))
    assert lift_model.cov == pytest.approx(cov + np.diag(DEFAULT_NOISE_FLOOR**2), rel=1e-12)
    assert np.all(lift_model.std >= DEFAULT_NOISE_FLOOR)


def test_whitening_gives_the_inverse_of_every_modality_block(lift_model):
    for t in (0, 150, lift_model.n_steps - 1):
        w = lift_model.whitening[t]
        for part in state.MODALITIES.values():
            block_inverse = np.linalg.inv(lift_model.cov[t][part, part])
            assert (w.T @ w)[part, part] == pytest.approx(block_inverse, rel=1e-8)
        off_diagonal = w.copy()
        for part in state.MODALITIES.values():
            off_diagonal[part, part] = 0.0
        assert not off_diagonal.any()


def test_mahalanobis_is_equation_2_per_modality(lift_model):
    t = 170
    x = lift_model.trials[1][t] + np.r_[np.zeros(9), 1.0, np.zeros(5)]
    distances = lift_model.mahalanobis(t, x)
    for name, part in state.MODALITIES.items():
        d = x[part] - lift_model.mean[t][part]
        expected = np.sqrt(d @ np.linalg.solve(lift_model.cov[t][part, part], d))
        assert distances[name] == pytest.approx(expected, rel=1e-9)
    series = lift_model.mahalanobis_series(lift_model.trials[1])
    assert series.shape == (lift_model.n_steps, 3)
    assert series[t, 0] == pytest.approx(distances["pose"], rel=1e-9)


@pytest.mark.parametrize("fixture", ["lift_model", "coarse_model"])
def test_thresholds_are_the_largest_training_distance(request, fixture):
    model = request.getfixturevalue(fixture)
    largest = np.max([model.mahalanobis_series(t).max(axis=0) for t in model.trials], 0)
    for name, value in zip(NAMES, largest, strict=True):
        assert model.thresholds[name] == pytest.approx(max(value, MIN_THRESHOLDS[name]), rel=1e-12)
    if fixture == "coarse_model":  # here the data set the gripper's threshold
        assert largest[2] > MIN_THRESHOLDS["gripper"]


def test_least_thresholds_are_chi_square_quantiles():
    from scipy.stats import chi2

    for name, part in state.MODALITIES.items():
        k = part.stop - part.start
        assert chi2.sf(MIN_THRESHOLDS[name] ** 2, k) == pytest.approx(1e-3, rel=1e-9)
    assert MIN_THRESHOLDS["pose"] > MIN_THRESHOLDS["wrench"] > MIN_THRESHOLDS["gripper"]


def test_training_trials_never_trigger_the_monitor(lift_model, lift_trials):
    for trial in lift_model.trials:
        assert run(lift_model, trial) is None
    # The raw trials too (timing not aligned), and one whose sensor flips q to -q.
    flipped = lift_trials[0].copy()
    flipped[::3, state.ORIENTATION] *= -1.0
    assert run(lift_model, flipped) is None
    assert run(lift_model, lift_trials[1]) is None


def test_fresh_nominal_executions_pass(lift_model):
    for seed in range(20, 25):
        assert run(lift_model, synthetic.grasp_and_lift(seed=seed)) is None


def test_q_and_minus_q_give_the_same_distances(lift_model):
    for t in (0, 120, 250):
        x = lift_model.trials[0][t] + 0.002  # off the mean in every dimension
        x[state.ORIENTATION] /= np.linalg.norm(x[state.ORIENTATION])
        flipped = x.copy()
        flipped[state.ORIENTATION] *= -1.0
        assert lift_model.mahalanobis(t, flipped) == lift_model.mahalanobis(t, x)
        assert lift_model.mahalanobis(t, x)["pose"] > 1.0
    series = lift_model.trials[0].copy()
    series[::2, state.ORIENTATION] *= -1.0
    assert lift_model.mahalanobis_series(series) == pytest.approx(
        lift_model.mahalanobis_series(lift_model.trials[0]), rel=1e-12
    )


def test_constant_dimensions_stay_finite_and_at_the_noise_floor():
    # No noise: g, h, force and torque are exactly constant in both trials.
    trials = [synthetic.reach(seed=0, noise=0.0), synthetic.reach(seed=1, noise=0.0, warp=0.2)]
    model = ActionModel.fit(trials)
    assert np.isfinite(model.cov).all() and np.isfinite(model.whitening).all()
    assert model.thresholds["gripper"] == MIN_THRESHOLDS["gripper"]
    assert model.thresholds["wrench"] == MIN_THRESHOLDS["wrench"]
    std = model.std
    assert std[:, 7:15] == pytest.approx(
        np.broadcast_to(DEFAULT_NOISE_FLOOR[7:15], (151, 8)), rel=1e-3
    )
    x = model.mean[60].copy()
    x[state.GRIPPER_WIDTH] += 1e-3  # one floor: 1 mm
    assert model.mahalanobis(60, x)["gripper"] == pytest.approx(1.0, rel=1e-3)
    x[state.FORCE.start] += 2.0 * DEFAULT_NOISE_FLOOR[state.FORCE.start]  # two floors
    assert model.mahalanobis(60, x)["wrench"] == pytest.approx(2.0, rel=1e-3)


def test_one_trial_is_enough():
    trial = synthetic.grasp(seed=3)
    model = ActionModel.fit([trial])
    assert model.n_steps == len(trial) and len(model.trials) == 1
    assert np.isfinite(model.cov).all()
    assert run(model, trial) is None


def test_custom_noise_floor_is_used():
    trials = [synthetic.reach(seed=0, noise=0.0), synthetic.reach(seed=1, noise=0.0)]
    floor = DEFAULT_NOISE_FLOOR * 2.0
    model = ActionModel.fit(trials, noise_floor=floor)
    assert np.array_equal(model.noise_floor, floor)
    assert model.std[:, 14] == pytest.approx(np.full(151, 0.1), rel=1e-3)


def test_split_keeps_shapes_and_recomputes_thresholds(coarse_model):
    lift_model = coarse_model
    head, tail = lift_model.split(130)
    assert (head.n_steps, tail.n_steps) == (130, lift_model.n_steps - 130)
    assert np.array_equal(head.mean, lift_model.mean[:130])
    assert np.array_equal(tail.cov, lift_model.cov[130:])
    assert np.array_equal(tail.trials[1], lift_model.trials[1][130:])
    for part in (head, tail):
        largest = np.max([part.mahalanobis_series(t).max(axis=0) for t in part.trials], 0)
        assert [part.thresholds[n] for n in NAMES] == pytest.approx(
            np.maximum(largest, [MIN_THRESHOLDS[n] for n in NAMES]), rel=1e-12
        )
    for name in NAMES:
        assert max(head.thresholds[name], tail.thresholds[name]) == pytest.approx(
            lift_model.thresholds[name], rel=1e-12
        )
    assert head.thresholds != tail.thresholds
    first, last = lift_model.split(1)[0], lift_model.split(lift_model.n_steps - 1)[1]
    assert first.n_steps == last.n_steps == 1


def test_refine_with_a_heavier_load_widens_fz_and_accepts_that_load(lift_model):
    """Fig. 6g-h: a heavier box fires, is refined in, then passes; a far heavier one fires."""
    heavy = synthetic.grasp_and_lift(seed=31, load_kg=1.5)
    anomaly = run(lift_model, heavy)
    assert anomaly is not None and anomaly.modality == "wrench"

    before = {k: np.array(v, copy=True) for k, v in lift_model.to_arrays().items()}
    refined = lift_model.refine(heavy)
    for key, value in lift_model.to_arrays().items():
        assert np.array_equal(value, before[key]), key  # the old model is unchanged
    assert refined.n_steps == lift_model.n_steps
    assert len(refined.trials) == 3 and len(lift_model.trials) == 2
    held = slice(175, refined.n_steps)  # after the load is taken over
    grown = refined.std[held, FZ] / lift_model.std[held, FZ]
    assert grown.min() > 3.5
    assert refined.mean[held, FZ].mean() < lift_model.mean[held, FZ].mean() - 2.0
    assert refined.thresholds != lift_model.thresholds or not np.array_equal(
        refined.cov, lift_model.cov
    )

    assert run(refined, synthetic.grasp_and_lift(seed=32, load_kg=1.5)) is None
    again = run(refined, synthetic.grasp_and_lift(seed=33, load_kg=4.0))
    assert again is not None and again.modality == "wrench"


def test_refine_aligns_a_differently_timed_trial():
    demo, rep = synthetic.demonstration_and_repetition(synthetic.grasp, seed=5)
    model = ActionModel.fit([demo, rep])
    slow = synthetic.grasp(seed=6, time_scale=1.25, warp=0.3)
    refined = model.refine(slow)
    cut = slow[: len(demo)]
    assert np.abs(cut[:, :3] - demo[:, :3]).max() > 0.04
    assert np.abs(refined.trials[2][:, :3] - demo[:, :3]).max() < 0.02
    h = state.GRASP_STATUS
    assert np.abs(cut[:, h] - demo[:, h]).sum() > 40.0  # unaligned, h switches 25 steps late
    assert np.abs(refined.trials[2][:, h] - demo[:, h]).sum() < 8.0  # aligned: a few steps
    assert run(refined, synthetic.grasp(seed=7)) is None


def test_same_seed_gives_identical_arrays(lift_trials):
    a = ActionModel.fit(list(lift_trials), seed=3)
    b = ActionModel.fit(list(lift_trials), seed=3)
    for key, value in a.to_arrays().items():
        assert np.array_equal(value, b.to_arrays()[key]), key
    assert np.array_equal(a.whitening, b.whitening)
    heavy = synthetic.grasp_and_lift(seed=40, load_kg=1.0)
    assert np.array_equal(a.refine(heavy).cov, b.refine(heavy).cov)


def test_thread_limit_does_not_change_the_result(lift_trials, lift_model, monkeypatch):
    from cip_bt.learning import encoding

    monkeypatch.setattr(encoding, "FIT_THREADS", None)
    unlimited = ActionModel.fit(list(lift_trials))
    assert np.array_equal(unlimited.cov, lift_model.cov)
    assert unlimited.thresholds == lift_model.thresholds


def test_arrays_round_trip_through_npz(lift_model):
    buffer = io.BytesIO()
    np.savez(buffer, **lift_model.to_arrays())
    buffer.seek(0)
    with np.load(buffer, allow_pickle=False) as data:
        loaded = ActionModel.from_arrays(dict(data))
    assert np.array_equal(loaded.mean, lift_model.mean)
    assert np.array_equal(loaded.cov, lift_model.cov)
    assert np.array_equal(loaded.whitening, lift_model.whitening)
    assert loaded.thresholds == lift_model.thresholds
    assert (loaded.rate_hz, loaded.components_per_second, loaded.seed) == (50.0, 1.0, 0)
    heavy = synthetic.grasp_and_lift(seed=31, load_kg=1.5)
    assert run(loaded, heavy) == run(lift_model, heavy)
    assert (
        loaded.mahalanobis_series(heavy[:301]).tolist()
        == lift_model.mahalanobis_series(heavy[:301]).tolist()
    )


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.pop("cov"), r"missing key 'cov' \(expected shape \(N, 15, 15\)\)"),
        (lambda a: a.pop("version"), "missing key 'version'"),
        (lambda a: a.update(cov=a["cov"][:-1]), r"arrays\['cov'\] must have shape \(N, 15, 15\)"),
        (lambda a: a.update(mean=a["mean"][:, :14]), r"arrays\['mean'\] must have shape \(N, 15\)"),
        (lambda a: a.update(trials=a["trials"][0]), r"arrays\['trials'\] must have shape"),
        (lambda a: a.update(thresholds=np.ones(2)), r"'thresholds'\] must have shape \(3,\)"),
        (lambda a: a.update(thresholds=-np.ones(3)), "every threshold must be > 0"),
        (lambda a: a.update(rate_hz=np.array([50.0])), r"arrays\['rate_hz'\] must have shape \(\)"),
        (lambda a: a.update(rate_hz=np.array(-1.0)), "rate_hz must be > 0, got -1.0"),
        (lambda a: a.update(seed=np.array(1.5)), "arrays: seed must be an int, got float 1.5"),
        (lambda a: a.update(noise_floor=np.ones(3)), r"arrays\['noise_floor'\] must have shape"),
        (lambda a: a.update(cov=-a["cov"]), "positive definite in every pose block"),
        (lambda a: a.update(version=np.array(9)), r"arrays\['version'\] must be 1"),
    ],
)
def test_from_arrays_rejects_bad_arrays(lift_model, change, message):
    arrays = lift_model.to_arrays()
    change(arrays)
    with pytest.raises(ValueError, match=message):
        ActionModel.from_arrays(arrays)


def _short(n: int) -> list[np.ndarray]:
    trial = synthetic.grasp(seed=0)
    return [trial[:n], trial[:n]]


@pytest.mark.parametrize(
    ("trials", "kwargs", "message"),
    [
        ([], {}, "trials must contain at least one trial"),
        ("lift", {"rate_hz": 0.0}, "rate_hz must be > 0, got 0.0"),
        ("lift", {"rate_hz": float("nan")}, "rate_hz must be finite, got nan"),
        ("lift", {"components_per_second": -1.0}, "components_per_second must be > 0, got -1.0"),
        ("lift", {"components_per_second": 60.0}, "expected at most one component per step"),
        ("lift", {"seed": -1}, r"seed must be in \[0, 4294967296\), got -1"),
        ("lift", {"seed": 2**32}, r"seed must be in \[0, 4294967296\), got 4294967296"),
        ("lift", {"noise_floor": np.ones(14)}, r"noise_floor must have shape \(15,\)"),
        ("lift", {"noise_floor": np.zeros(15)}, "noise_floor must be finite and > 0"),
        (_short(45), {}, r"trials\[0\] must have at least 50 samples, got 45"),
        (
            _short(90),
            {"rate_hz": 100.0},
            r"trials\[1\] must have at least 100 samples, got 90"[:0]
            + r"trials\[0\] must have at least 100 samples, got 90",
        ),
        ([np.zeros((60, 15))], {}, "trials\\[0\\] has a quaternion of norm 0.000"),
        ([np.zeros((60, 13))], {}, r"trials\[0\] must have shape \(N, 15\)"),
        ("nan", {}, r"trials\[1\] contains NaN or inf \(first at step 12, dimension fz\)"),
        ("inf", {}, r"trials\[0\] contains NaN or inf \(first at step 3, dimension x\)"),
    ],
)
def test_fit_rejects_bad_input(lift_trials, trials, kwargs, message):
    demo, rep = (np.array(t, copy=True) for t in lift_trials)
    if trials == "lift":
        trials = [demo, rep]
    elif trials == "nan":
        rep[12, FZ] = np.nan
        trials = [demo, rep]
    elif trials == "inf":
        demo[3, 0] = np.inf
        trials = [demo, rep]
    with pytest.raises(ValueError, match=message):
        ActionModel.fit(trials, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rate_hz": "50"}, "rate_hz must be a number, got str '50'"),
        ({"rate_hz": True}, "rate_hz must be a number, got bool True"),
        ({"components_per_second": None}, "components_per_second must be a number, got NoneType"),
        ({"seed": 1.5}, "seed must be an int, got float 1.5"),
        ({"seed": np.float64(2.0)}, "seed must be an int, got float64"),
        ({"seed": False}, "seed must be an int, got bool False"),
    ],
)
def test_fit_refuses_arguments_of_a_wrong_type_with_type_error(lift_trials, kwargs, message):
    with pytest.raises(TypeError, match=message):
        ActionModel.fit(list(lift_trials), **kwargs)


def test_fit_takes_numpy_scalars(lift_trials, lift_model):
    model = ActionModel.fit(list(lift_trials), rate_hz=np.float64(50.0), seed=np.int64(0))
    assert (model.rate_hz, model.seed) == (50.0, 0)
    assert type(model.rate_hz) is float and type(model.seed) is int
    assert np.array_equal(model.cov, lift_model.cov)


def test_short_trials_need_one_more_step_than_the_monitor_run():
    with pytest.raises(ValueError, match=r"must have at least 31 samples, got 30"):
        ActionModel.fit(_short(30), rate_hz=10.0)
    assert ActionModel.fit(_short(31), rate_hz=10.0).n_steps == 31


def test_split_and_distance_arguments_are_checked(lift_model):
    n = lift_model.n_steps
    for t in (0, n, -1, n + 5):
        with pytest.raises(ValueError, match=rf"t must be in \[1, {n - 1}\], got {t}"):
            lift_model.split(t)
    for t in (2.5, "3", True, None):
        with pytest.raises(TypeError, match="t must be an int, got"):
            lift_model.split(t)
    x = lift_model.mean[0]
    with pytest.raises(ValueError, match=rf"t must be in \[0, {n - 1}\], got {n}"):
        lift_model.mahalanobis(n, x)
    with pytest.raises(TypeError, match="t must be an int, got float 1.0"):
        lift_model.mahalanobis(1.0, x)
    assert lift_model.mahalanobis(np.int64(3), x) == lift_model.mahalanobis(3, x)
    with pytest.raises(ValueError, match=r"x must have shape \(15,\), got \(14,\)"):
        lift_model.mahalanobis(0, x[:14])
    with pytest.raises(ValueError, match="x must be finite"):
        lift_model.mahalanobis(0, np.r_[x[:14], np.inf])
    with pytest.raises(ValueError, match="quaternion of norm 2.000"):
        lift_model.mahalanobis(0, np.r_[x[:3], 2.0 * x[3:7], x[7:]])
    with pytest.raises(ValueError, match=rf"x must have {n} samples, got 10"):
        lift_model.mahalanobis_series(lift_model.mean[:10])


def test_refine_rejects_bad_trials_and_changes_nothing(lift_model):
    before = lift_model.to_arrays()
    bad = synthetic.grasp_and_lift(seed=50)
    bad[40, 2] = np.nan
    with pytest.raises(ValueError, match=r"trial contains NaN or inf \(first at step 40"):
        lift_model.refine(bad)
    with pytest.raises(ValueError, match="trial must have at least 50 samples, got 49"):
        lift_model.refine(synthetic.grasp_and_lift(seed=50)[:49])
    with pytest.raises(ValueError, match=r"trial must have shape \(N, 15\)"):
        lift_model.refine(np.zeros((60, 15, 1)))
    after = lift_model.to_arrays()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    assert len(lift_model.trials) == 2


@pytest.mark.parametrize("dimension", [FZ, 0])
def test_fit_refuses_trials_whose_encoding_overflows(lift_trials, dimension):
    # Finite values, but squares of 1e160 are infinite: the encoding would be NaN.
    demo, rep = (np.array(t, copy=True) for t in lift_trials)
    demo[50, dimension] = 1e160
    message = r"^trials: the encoding is not finite .*1e\+160, too large"
    with np.errstate(all="ignore"), pytest.raises(ValueError, match=message):
        ActionModel.fit([demo, rep])


def test_refine_refuses_a_trial_whose_encoding_overflows(lift_model):
    before = lift_model.to_arrays()
    trial = synthetic.grasp_and_lift(seed=50)
    trial[60, FZ] = -1e160
    message = r"^trial: the encoding is not finite"
    with np.errstate(all="ignore"), pytest.raises(ValueError, match=message):
        lift_model.refine(trial)
    after = lift_model.to_arrays()
    assert all(np.array_equal(before[k], after[k]) for k in before)


def test_large_but_encodable_values_fit_finitely(lift_trials):
    demo, rep = (np.array(t, copy=True) for t in lift_trials)
    demo[50, FZ] = 1e6
    model = ActionModel.fit([demo, rep])
    assert np.isfinite(model.mean).all() and np.isfinite(model.cov).all()
    assert all(np.isfinite(v) for v in model.thresholds.values())


@pytest.mark.parametrize("name", ["mean", "cov", "whitening", "noise_floor"])
def test_learned_arrays_are_read_only(lift_model, name):
    array = getattr(lift_model, name)
    assert not array.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        array[0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        array += 1.0


def test_trials_and_thresholds_are_read_only(lift_model):
    assert isinstance(lift_model.trials, tuple)
    with pytest.raises(ValueError, match="read-only"):
        lift_model.trials[0][0, 0] = 1.0
    with pytest.raises(TypeError):
        lift_model.thresholds["pose"] = 1.0  # type: ignore[index]
    assert dict(lift_model.thresholds) == lift_model.thresholds


@pytest.mark.parametrize("name", ["mean", "thresholds", "n_steps", "seed", "step_distances"])
def test_a_model_cannot_be_changed_after_it_is_made(lift_model, name):
    with pytest.raises(AttributeError, match="cannot be changed"):
        setattr(lift_model, name, getattr(lift_model, name))


def test_the_constructor_keeps_copies_so_the_callers_arrays_stay_theirs(lift_model):
    mean = lift_model.mean.copy()
    model = ActionModel(
        mean=mean,
        cov=lift_model.cov,
        thresholds=lift_model.thresholds,
        trials=lift_model.trials,
        rate_hz=lift_model.rate_hz,
        components_per_second=1.0,
        seed=0,
        noise_floor=lift_model.noise_floor,
        whitening=lift_model.whitening,
    )
    before = model.mahalanobis(10, lift_model.trials[1][10])
    mean[10, 0] += 1.0  # the caller's array, still writable, is not the model's
    assert mean.flags.writeable and model.mahalanobis(10, lift_model.trials[1][10]) == before


def test_copies_and_pickles_are_equal_and_read_only(lift_model):
    import copy
    import pickle

    x = lift_model.trials[1][40]
    for other in (
        copy.copy(lift_model),
        copy.deepcopy(lift_model),
        pickle.loads(pickle.dumps(lift_model)),
    ):
        assert not other.mean.flags.writeable and not other.trials[0].flags.writeable
        assert other.mahalanobis(40, x) == lift_model.mahalanobis(40, x)
        assert other.thresholds == lift_model.thresholds


def test_step_distances_are_the_series_distances_step_by_step(lift_model):
    series = lift_model.trials[1]
    table = lift_model.step_distances
    assert table is lift_model.step_distances  # built once
    expected = lift_model.mahalanobis_series(series)
    got = np.array([table.at(t, x) for t, x in enumerate(series)])
    assert np.allclose(got, expected, rtol=1e-12, atol=1e-12)


def test_eq4_raw_thresholds_lie_beside_the_floor(lift_model, lift_trials):
    # the raw value is the largest distance of any training sample (Eq. 4)
    for name in NAMES:
        largest = max(
            lift_model.mahalanobis_series(t)[:, NAMES.index(name)].max() for t in lift_model.trials
        )
        assert lift_model.raw_thresholds[name] == pytest.approx(largest, rel=1e-12)
        assert lift_model.thresholds[name] == max(largest, MIN_THRESHOLDS[name])
    # two near-identical trials: the floor decides at least one modality
    assert any(lift_model.thresholds[n] > lift_model.raw_thresholds[n] for n in NAMES)
    assert lift_model.threshold_rule == "eq4-floor"


def test_without_the_floor_the_thresholds_are_eq4s_and_refine_and_split_keep_the_rule(
    lift_trials,
):
    bare = ActionModel.fit(list(lift_trials), threshold_rule="eq4")
    assert bare.thresholds == bare.raw_thresholds
    assert any(bare.thresholds[n] < MIN_THRESHOLDS[n] for n in NAMES)
    head, tail = bare.split(120)
    refined = bare.refine(lift_trials[1])
    for part in (head, tail, refined):
        assert part.threshold_rule == "eq4" and part.thresholds == part.raw_thresholds
    floored_head = ActionModel.fit(list(lift_trials)).split(120)[0]
    assert floored_head.threshold_rule == "eq4-floor"
    assert all(floored_head.thresholds[n] >= MIN_THRESHOLDS[n] for n in NAMES)
    with pytest.raises(TypeError, match="threshold_rule must be a str"):
        ActionModel.fit(list(lift_trials), threshold_rule=False)


def test_raw_thresholds_and_the_rule_are_saved_and_old_arrays_still_load(lift_trials):
    bare = ActionModel.fit(list(lift_trials), threshold_rule="eq4")
    arrays = bare.to_arrays()
    assert arrays["threshold_floor"].dtype.kind == "i"  # integers: what the codec allows
    again = ActionModel.from_arrays(arrays)
    assert again.threshold_rule == "eq4" and again.raw_thresholds == bare.raw_thresholds
    # arrays saved before these keys existed: raw values computed again, the floor on
    new_keys = ("raw_thresholds", "threshold_floor", "threshold_rule")
    old = {k: v for k, v in arrays.items() if k not in new_keys}
    loaded = ActionModel.from_arrays(old)
    assert loaded.threshold_rule == "eq4-floor"
    assert loaded.raw_thresholds == pytest.approx(bare.raw_thresholds, rel=1e-12)
    with pytest.raises(ValueError, match=r"arrays\['threshold_floor'\] must be 0 or 1"):
        ActionModel.from_arrays({**arrays, "threshold_floor": np.array(2)})
    with pytest.raises(ValueError, match=r"arrays\['raw_thresholds'\] must have shape"):
        ActionModel.from_arrays({**arrays, "raw_thresholds": np.array([1.0, np.nan, 1.0])})
