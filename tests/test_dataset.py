"""Recorded demonstrations in HDF5: the layout, the exact round trip, foreign files."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

h5py = pytest.importorskip("h5py")

from cip_bt.data import shipped_tree  # noqa: E402
from cip_bt.dataset import DatasetError, export_dataset, read_dataset  # noqa: E402
from cip_bt.dataset.write import require_h5py  # noqa: E402
from cip_bt.graph import TaskGraph  # noqa: E402
from cip_bt.learning import MIN_THRESHOLDS  # noqa: E402
from cip_bt.learning.synthetic import grasp  # noqa: E402
from cip_bt.state import CONTROL_RATE_HZ, GRIPPER_WIDTH  # noqa: E402


@pytest.fixture(scope="module")
def box_sorting() -> TaskGraph:
    return TaskGraph.load(shipped_tree("box-sorting"))


@pytest.fixture(scope="module")
def exported(box_sorting, tmp_path_factory):
    return export_dataset(box_sorting, tmp_path_factory.mktemp("h5") / "box.h5")


def test_round_trip_gives_the_same_arrays_bit_for_bit(box_sorting, exported):
    recording = read_dataset(exported)
    assert recording.exact and recording.scene == "box-sorting"
    imported = recording.to_graph()
    assert list(imported.actions) == list(box_sorting.actions) == ["s1A", "s1B", "s2"]
    for name, action in box_sorting.actions.items():
        mine, theirs = imported.action(name).model, action.model
        assert len(mine.trials) == len(theirs.trials) == 3
        for got, want in zip(mine.trials, theirs.trials, strict=True):
            assert np.array_equal(got, want)
        for key in ("mean", "cov", "whitening", "noise_floor"):
            assert np.array_equal(getattr(mine, key), getattr(theirs, key)), key
        assert mine.thresholds == theirs.thresholds
        assert imported.action(name).source == action.source
        assert imported.action(name).origin == action.origin
    assert list(imported.nodes.values()) == list(box_sorting.nodes.values())
    assert imported.edits == box_sorting.edits
    assert (imported.name, imported.revision, imported.parameters) == (
        box_sorting.name,
        box_sorting.revision,
        box_sorting.parameters,
    )


def test_the_file_is_laid_out_as_robomimic_lays_out_datasets(box_sorting, exported):
    with h5py.File(exported, "r") as f:
        data = f["data"]
        demos = sorted(data, key=lambda k: int(k.split("_")[1]))
        assert demos == [f"demo_{k}" for k in range(9)]
        trials = [t for a in box_sorting.actions.values() for t in a.model.trials]
        assert data.attrs["total"] == sum(len(t) for t in trials)
        env = json.loads(data.attrs["env_args"])
        assert env["env_name"] == "box-sorting" and env["type"] == 2  # robomimic's GYM_TYPE
        assert env["env_kwargs"]["rate_hz"] == CONTROL_RATE_HZ
        assert set(env) == {"env_name", "type", "env_kwargs"}
        mask = {k: [d.decode() for d in f["mask"][k][()]] for k in f["mask"]}
        assert mask == {
            "s1A": ["demo_0", "demo_1", "demo_2"],
            "s1B": ["demo_3", "demo_4", "demo_5"],
            "s2": ["demo_6", "demo_7", "demo_8"],
        }
        demo = data["demo_4"]
        trial = box_sorting.action("s1B").model.trials[1]
        assert demo.attrs["num_samples"] == len(trial) == 404
        assert (demo.attrs["action"], demo.attrs["trial"]) == ("s1B", 1)
        assert demo.attrs["rate_hz"] == CONTROL_RATE_HZ
        obs = demo["obs"]
        assert obs["robot0_eef_quat"].attrs["quat_order"] == "xyzw"
        assert np.array_equal(obs["robot0_eef_quat"][()], trial[:, [4, 5, 6, 3]])
        assert np.array_equal(obs["robot0_eef_pos"][()], trial[:, :3])
        assert np.array_equal(obs["robot0_eef_wrench"][()], trial[:, 7:13])
        assert obs["robot0_gripper_width"].shape == obs["robot0_grasp"].shape == (404, 1)
        qpos = obs["robot0_gripper_qpos"][()]
        assert np.array_equal(qpos[:, 0] - qpos[:, 1], trial[:, GRIPPER_WIDTH])
        # robomimic's transitions: the tracker's command of each step is the next sample
        assert np.array_equal(demo["actions"][()], np.concatenate([trial[1:], trial[-1:]]))
        assert demo["actions"].attrs["quat_order"] == "wxyz"
        assert np.array_equal(demo["next_obs/robot0_eef_pos"][()][:-1], trial[1:, :3])
        assert set(demo["next_obs"]) == set(obs)
        assert demo["rewards"][()].tolist() == [0.0] * 403 + [1.0]
        assert demo["dones"][()].tolist() == [0] * 403 + [1]
        layout = json.loads(demo.attrs["state_layout"])
        assert layout["state"][3:7] == ["qw", "qx", "qy", "qz"]
        assert layout["obs"]["robot0_eef_quat"] == ["qx", "qy", "qz", "qw"]
        edits = json.loads(data.attrs["edits"])
        assert [e["kind"] for e in edits] == [e.kind for e in box_sorting.edits]
        assert edits[2]["anomaly"]["modality"] == "gripper"
        graph = json.loads(data.attrs["graph"])
        assert [a["demos"] for a in graph["actions"]] == list(mask.values())


def test_the_first_demonstration_is_rejoined_across_the_split(box_sorting, exported):
    first = read_dataset(exported).first_demonstration()
    head, tail = (box_sorting.action(n).model.trials[0] for n in ("s1A", "s1B"))
    assert first.shape == (164 + 404, 15)
    assert np.array_equal(first, np.concatenate([head, tail]))


def test_refit_keeps_the_structure_and_encodes_again(box_sorting, exported):
    refit = read_dataset(exported).to_graph(refit=True)
    assert refit.paths() == box_sorting.paths() and refit.edits == box_sorting.edits
    for name, action in box_sorting.actions.items():
        model = refit.action(name).model
        assert model.n_steps == action.n_steps
        # the first trial is the time axis, the others are aligned onto it again
        assert np.allclose(model.trials[0], action.model.trials[0], atol=1e-12)
        assert all(model.thresholds[k] >= MIN_THRESHOLDS[k] for k in MIN_THRESHOLDS)
    assert not np.array_equal(refit.action("s1A").model.mean, box_sorting.action("s1A").model.mean)


def test_extra_keys_are_ignored_and_listed(box_sorting, exported, tmp_path):
    path = tmp_path / "extra.h5"
    path.write_bytes(exported.read_bytes())
    with h5py.File(path, "a") as f:
        for name in f["data"]:
            n = f["data"][name].attrs["num_samples"]
            f["data"][name]["obs"].create_dataset("robot0_joint_pos", data=np.zeros((n, 7)))
            f["data"][name].create_dataset("states", data=np.zeros((n, 32)))
    recording = read_dataset(path)
    assert "ignored: robot0_joint_pos" in recording.mapping
    assert (
        "not read: actions, dones, next_obs, rewards, states (cip_bt learns from observations)"
        in recording.mapping
    )
    imported = recording.to_graph()
    assert np.array_equal(imported.action("s2").model.mean, box_sorting.action("s2").model.mean)


def _robomimic_file(path, trials, *, wrench=False, quat_order=None, rate=50, grasp=False):
    """Trials written under robomimic's usual names: quaternion x, y, z, w; two fingers."""
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs["env_args"] = json.dumps(
            {"env_name": "Lift", "env_type": 1, "env_kwargs": {"control_freq": rate}}
        )
        data.attrs["total"] = sum(len(t) for t in trials)
        for k, trial in enumerate(trials):
            demo = data.create_group(f"demo_{k}")
            demo.attrs["num_samples"] = len(trial)
            demo.create_dataset("actions", data=np.zeros((len(trial), 7)))
            obs = demo.create_group("obs")
            obs["robot0_eef_pos"] = trial[:, :3]
            obs["robot0_eef_quat"] = trial[:, [4, 5, 6, 3]]
            if quat_order:
                obs["robot0_eef_quat"].attrs["quat_order"] = quat_order
            g = trial[:, GRIPPER_WIDTH]
            obs["robot0_gripper_qpos"] = np.stack([g / 2, -g / 2], axis=1)
            obs["robot0_joint_pos"] = np.zeros((len(trial), 7))
            obs["object"] = np.zeros((len(trial), 10))
            if grasp:
                obs["robot0_grasp"] = trial[:, 14:15]
            if wrench:
                obs["robot0_eef_force"] = trial[:, 7:10]
                obs["robot0_eef_torque"] = trial[:, 10:13]
        f.create_group("mask").create_dataset("train", data=np.array([b"demo_0"]))
    return path


@pytest.fixture(scope="module")
def trials():
    return [grasp(seed=0), grasp(seed=1, time_scale=1.1, noise=1.0)]


def test_robomimic_names_map_with_each_key_named(trials, tmp_path):
    path = _robomimic_file(tmp_path / "lift.h5", trials)
    recording = read_dataset(path, fill={"wrench": 0.0, "h": -1.0})
    assert recording.mapping == (
        "robot0_eef_pos (N, 3) -> x, y, z",
        "robot0_eef_quat (N, 4), order xyzw, order not stated: robomimic's assumed "
        "-> qw, qx, qy, qz",
        "fx..tz: filled with 0 (fill wrench=0)",
        "robot0_gripper_qpos (N, 2), two finger positions -> g = qpos[:, 0] - qpos[:, 1]",
        "h: filled with -1 (fill h=-1)",
        "ignored: object, robot0_joint_pos",
        "not read: actions (cip_bt learns from observations)",
    )
    for demo, trial in zip(recording.demonstrations, trials, strict=True):
        assert np.array_equal(demo.states[:, :7], trial[:, :7])  # quaternion back to w first
        assert np.allclose(demo.states[:, GRIPPER_WIDTH], trial[:, GRIPPER_WIDTH], atol=1e-15)
        assert (demo.states[:, 7:13] == 0).all() and (demo.states[:, 14] == -1).all()
        assert demo.action == "s1" and demo.rate_hz == CONTROL_RATE_HZ
    graph = recording.to_graph()
    assert graph.name == "Lift" and graph.paths() == [["s1"]]
    assert len(graph.action("s1").model.trials) == 2


def test_force_and_torque_keys_give_the_wrench(trials, tmp_path):
    path = _robomimic_file(tmp_path / "ft.h5", trials, wrench=True, quat_order="xyzw")
    recording = read_dataset(path, fill={"h": 0.0})
    assert (
        "robot0_eef_force (N, 3) -> fx, fy, fz; robot0_eef_torque (N, 3) -> tx, ty, tz"
        in recording.mapping
    )
    assert np.array_equal(recording.demonstrations[1].states[:, 7:13], trials[1][:, 7:13])


def test_a_missing_wrench_is_refused_naming_file_and_key(trials, tmp_path):
    path = _robomimic_file(tmp_path / "lift.h5", trials)
    with pytest.raises(DatasetError) as error:
        read_dataset(path, fill={"h": -1.0})
    message = str(error.value)
    assert message.startswith(f"{path}: data/demo_0/obs: no key for fx..tz")
    assert "robot0_eef_wrench" in message and "--fill wrench=VALUE" in message


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("order", "quat_order 'abcd' is not one of ['wxyz', 'xyzw']"),
        ("length", "data/demo_1/obs/robot0_eef_pos: 10 samples, num_samples says"),
        ("position", "no 'robot0_eef_pos' (the end-effector position); it cannot be filled"),
        ("norm", "data/demo_0/obs has a quaternion of norm 2.000 at step 0"),
    ],
)
def test_bad_files_are_refused_with_the_key(trials, tmp_path, change, message):
    path = _robomimic_file(
        tmp_path / "bad.h5",
        trials,
        wrench=True,
        quat_order="abcd" if change == "order" else None,
    )
    with h5py.File(path, "a") as f:
        if change == "length":
            del f["data/demo_1/obs/robot0_eef_pos"]
            f["data/demo_1/obs/robot0_eef_pos"] = np.zeros((10, 3))
        if change == "position":
            del f["data/demo_0/obs/robot0_eef_pos"]
        if change == "norm":
            f["data/demo_0/obs/robot0_eef_quat"][0] = [0.0, 0.0, 0.0, 2.0]
    with pytest.raises(DatasetError, match="^" + str(path)) as error:
        read_dataset(path, fill={"h": -1.0})
    assert message in str(error.value)


def test_not_an_hdf5_file_and_no_data_group(tmp_path):
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5")
    with pytest.raises(DatasetError, match="not a readable HDF5 file"):
        read_dataset(text)
    empty = tmp_path / "empty.h5"
    h5py.File(empty, "w").close()
    with pytest.raises(DatasetError, match=f"^{empty}: no 'data' group"):
        read_dataset(empty)
    with pytest.raises(DatasetError, match="no such file"):
        read_dataset(tmp_path / "none.h5")


@pytest.mark.parametrize(
    ("fill", "message"),
    [
        ({"pose": 0.0}, "'pose' cannot be filled"),
        ({"h": 0.5}, "-1, 0 or 1"),
        ({"wrench": float("nan")}, "finite"),
    ],
)
def test_bad_fills_are_refused(exported, fill, message):
    with pytest.raises(DatasetError, match=message):
        read_dataset(exported, fill=fill)


def test_a_failed_export_leaves_the_old_file_intact(box_sorting, exported, tmp_path, monkeypatch):
    path = tmp_path / "box.h5"
    path.write_bytes(exported.read_bytes())
    before = path.read_bytes()
    from cip_bt.dataset import write

    def broken(handle, graph, scene):
        handle.create_group("data")
        raise OSError("disk full")

    monkeypatch.setattr(write, "_write", broken)
    with pytest.raises(OSError, match="disk full"):
        export_dataset(box_sorting, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["box.h5"]


def test_without_h5py_the_error_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "h5py", None)
    with pytest.raises(ImportError, match=r"pip install 'cip-bt\[hdf5\]'"):
        require_h5py()


def test_a_graph_must_be_a_task_graph(tmp_path):
    with pytest.raises(TypeError, match="TaskGraph"):
        export_dataset({"s1": None}, tmp_path / "x.h5")


def test_a_20_hz_file_is_resampled_to_50_hz_and_the_import_says_how(tmp_path):
    """Position linear, orientation by slerp, h held: checked against the motion itself."""
    n, rate = 41, 20.0  # 2 s at 20 Hz
    t = np.arange(n) / rate
    trial = np.zeros((n, 15))
    trial[:, 0] = 0.4 + 0.1 * t  # straight line: linear interpolation is exact
    angle = 0.5 * t  # a constant-rate turn about z: slerp is exact
    trial[:, 3], trial[:, 6] = np.cos(angle / 2), np.sin(angle / 2)
    trial[:, GRIPPER_WIDTH] = 0.08
    trial[:, 14] = np.where(t >= 1.03, 1.0, -1.0)  # closes between two recorded samples
    path = _robomimic_file(tmp_path / "lift20.h5", [trial], rate=20, grasp=True)
    recording = read_dataset(path, fill={"wrench": 0.0})
    (demo,) = recording.demonstrations
    assert (demo.rate_hz, demo.recorded_hz) == (CONTROL_RATE_HZ, 20.0)
    assert demo.states.shape == (101, 15)  # 2 s at 50 Hz, both ends kept
    s = np.arange(101) / CONTROL_RATE_HZ
    assert np.allclose(demo.states[:, 0], 0.4 + 0.1 * s, atol=1e-12)
    assert np.allclose(demo.states[:, 3], np.cos(0.25 * s), atol=1e-12)
    assert np.allclose(demo.states[:, 6], np.sin(0.25 * s), atol=1e-12)
    # held: the status of the last recorded sample at or before each step (1.05 s on)
    assert demo.states[:, 14].tolist() == [-1.0] * 53 + [1.0] * 48
    assert recording.mapping[-1] == (
        "resampled: demo_0 recorded at 20 Hz, now 50 Hz on the same time span; orientation "
        "by quaternion slerp; position, wrench and g linearly; h held from the last recorded "
        "sample"
    )
    assert recording.to_graph().action("s1").model.n_steps == 101


def test_stored_models_are_not_used_for_resampled_trials(exported, tmp_path):
    path = tmp_path / "box25.h5"
    path.write_bytes(exported.read_bytes())
    with h5py.File(path, "a") as f:
        for name in f["data"]:
            f["data"][name].attrs["rate_hz"] = 25.0
    recording = read_dataset(path)
    assert not recording.exact and recording.models == {}
    assert recording.mapping[-1].startswith("stored models not used: the trials were resampled")
    assert all(d.recorded_hz == 25.0 for d in recording.demonstrations)
    assert len(recording.demonstrations[0].states) == 2 * 164 - 1
