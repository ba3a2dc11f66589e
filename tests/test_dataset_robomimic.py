"""An exported dataset is one robomimic reads with its defaults.

The first test checks, without robomimic, every key and attribute robomimic 0.3.0's
``SequenceDataset`` and the helpers of its training script read (``dataset.py``:
``load_demo_info``, ``load_dataset_in_memory``; ``file_utils.py``:
``get_env_metadata_from_dataset``, ``get_shape_metadata_from_dataset``); the others load
the file with robomimic itself where it is installed (``scripts/setup-env.sh``).
"""

from __future__ import annotations

import json
import runpy
from pathlib import Path

import numpy as np
import pytest

h5py = pytest.importorskip("h5py")

from cip_bt.data import shipped_tree  # noqa: E402
from cip_bt.dataset import export_dataset, read_dataset  # noqa: E402
from cip_bt.dataset.layout import OBS_KEYS  # noqa: E402
from cip_bt.dataset.transitions import SEQUENCE_DATASET_READS  # noqa: E402
from cip_bt.graph import TaskGraph  # noqa: E402

DATASET_KEYS = ("actions", "rewards", "dones")  # robomimic's config.train.dataset_keys
ENV_TYPES = {1: "ROBOSUITE_TYPE", 2: "GYM_TYPE", 3: "IG_MOMART_TYPE"}  # envs/env_base.py
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "robomimic_bc.py"


@pytest.fixture(scope="module")
def example():
    """The BC example's functions; skips where robomimic is not installed."""
    pytest.importorskip("torch")
    pytest.importorskip("robomimic")
    module = runpy.run_path(str(EXAMPLE), run_name="example")
    module["import_torchvision_on_cpu"]()  # robomimic's training helpers import torchvision
    return module


@pytest.fixture(scope="module")
def box_graph() -> TaskGraph:
    return TaskGraph.load(shipped_tree("box-sorting"))


@pytest.fixture(scope="module")
def exported(box_graph, tmp_path_factory):
    return export_dataset(box_graph, tmp_path_factory.mktemp("robomimic") / "box.hdf5")


def test_every_key_robomimic_reads_is_there_as_it_reads_it(exported):
    assert len(SEQUENCE_DATASET_READS) == 9  # the list this test goes through
    with h5py.File(exported, "r") as f:
        demos = list(f["data"].keys())
        # load_demo_info sorts by int(elem[5:]): every member of data is demo_<int>
        order = np.argsort([int(name[5:]) for name in demos])
        assert [demos[i] for i in order] == [f"demo_{k}" for k in range(9)]
        env = json.loads(f["data"].attrs["env_args"])
        assert isinstance(env["env_name"], str) and env["type"] in ENV_TYPES
        assert isinstance(env["env_kwargs"], dict)
        for name in demos:
            demo = f["data"][name]
            n = demo.attrs["num_samples"]
            assert isinstance(n, (int, np.integer)) and n >= 1
            for key in OBS_KEYS:
                obs, following = demo["obs"][key], demo["next_obs"][key]
                assert obs.ndim == 2 and obs.shape == following.shape and len(obs) == n
                assert np.array_equal(following[:-1], obs[1:])
            assert demo["actions"].shape == (n, 15)  # get_shape_metadata: shape[1]
            assert demo["rewards"].shape == demo["dones"].shape == (n,)
            assert demo["dones"][-1] == 1 and demo["dones"][()].sum() == 1
        # filter keys: the demo names as bytes
        for key in f["mask"]:
            names = [elem.decode("utf-8") for elem in np.array(f[f"mask/{key}"][:])]
            assert names and set(names) <= set(demos)


def test_an_older_file_still_imports(box_graph, exported, tmp_path):
    """A format-1 file (no transitions, a text env_type) restores the graph exactly."""
    path = tmp_path / "v1.hdf5"
    path.write_bytes(exported.read_bytes())
    with h5py.File(path, "a") as f:
        f["data"].attrs["cip_bt_format_version"] = 1
        f["data"].attrs["env_args"] = json.dumps(
            {"env_name": "box-sorting", "env_type": "cip_bt",
             "env_kwargs": {"scene": "box-sorting", "rate_hz": 50.0}}
        )
        for name in f["data"]:
            for key in ("next_obs", *DATASET_KEYS):
                del f["data"][name][key]
    graph = read_dataset(path).to_graph()
    for name, action in box_graph.actions.items():
        assert np.array_equal(graph.action(name).model.mean, action.model.mean)


def test_sequence_dataset_loads_the_export_with_its_defaults(exported, box_graph, example):
    dataset_module = pytest.importorskip("robomimic.utils.dataset")
    file_utils = pytest.importorskip("robomimic.utils.file_utils")
    dataset = dataset_module.SequenceDataset(
        hdf5_path=str(exported),
        obs_keys=OBS_KEYS,
        dataset_keys=DATASET_KEYS,
        load_next_obs=True,
        hdf5_cache_mode="all",  # robomimic's training default
    )
    print(dataset)
    samples = sum(len(t) for a in box_graph.actions.values() for t in a.model.trials)
    assert len(dataset) == samples and dataset.n_demos == 9
    item = dataset[0]
    print({k: v.shape for k, v in item["obs"].items()}, item["actions"].shape)
    assert item["actions"].shape == (1, 15) and item["obs"]["robot0_eef_quat"].shape == (1, 4)
    first = box_graph.action("s1A").model.trials[0]
    assert np.allclose(item["actions"][0], first[1], atol=1e-6)  # float32 in robomimic
    assert set(item["next_obs"]) == set(OBS_KEYS)
    env = file_utils.get_env_metadata_from_dataset(str(exported))
    assert (env["env_name"], env["type"]) == ("box-sorting", 2)
    split = dataset_module.SequenceDataset(
        hdf5_path=str(exported), obs_keys=OBS_KEYS, dataset_keys=DATASET_KEYS,
        filter_by_attribute="s1B",
    )
    assert split.demos == ["demo_3", "demo_4", "demo_5"]


def test_robomimic_reads_the_shapes_a_policy_needs(exported, example):
    obs_utils = pytest.importorskip("robomimic.utils.obs_utils")
    file_utils = pytest.importorskip("robomimic.utils.file_utils")
    obs_utils.initialize_obs_utils_with_obs_specs({"obs": {"low_dim": list(OBS_KEYS)}})
    shapes = file_utils.get_shape_metadata_from_dataset(str(exported), all_obs_keys=OBS_KEYS)
    print(dict(shapes))
    assert shapes["ac_dim"] == 15 and not shapes["use_images"]
    assert [list(shapes["all_shapes"][k]) for k in OBS_KEYS] == [[3], [4], [6], [1], [1], [2]]


@pytest.mark.slow
def test_the_bc_example_trains_and_reloads_a_policy(exported, example, tmp_path, capsys):
    out = tmp_path / "bc"
    argv = [str(exported), "--out", str(out), "--epochs", "2", "--steps", "5"]
    assert example["main"](argv) == 0
    printed = capsys.readouterr().out
    print(printed[printed.index("epoch   1"):])
    losses = [float(line.split()[-1]) for line in printed.splitlines() if line.startswith("epoch")]
    assert len(losses) == 2 and all(np.isfinite(losses))
    assert [p.name for p in out.iterdir()] == ["model.pth"]  # written whole, no leftovers
    file_utils = pytest.importorskip("robomimic.utils.file_utils")
    policy, _ = file_utils.policy_from_checkpoint(ckpt_path=str(out / "model.pth"), device="cpu")
    policy.start_episode()
    obs, recorded = example["first_step"](exported)
    action = policy(obs)
    assert action.shape == recorded.shape == (15,) and np.all(np.abs(action) <= 1.0)
