"""A graph taught with a camera in HDF5: its feature as obs/object_colour, read back."""

from __future__ import annotations

import json

import numpy as np
import pytest

h5py = pytest.importorskip("h5py")

from cip_bt.data import shipped_tree  # noqa: E402
from cip_bt.dataset import export_dataset, read_dataset  # noqa: E402
from cip_bt.graph import TaskGraph  # noqa: E402
from cip_bt.state import VISION, VISION_LAYOUT  # noqa: E402


@pytest.fixture(scope="module")
def colours() -> TaskGraph:
    return TaskGraph.load(shipped_tree("colour-sorting"))


@pytest.fixture(scope="module")
def exported(colours, tmp_path_factory):
    return export_dataset(colours, tmp_path_factory.mktemp("h5") / "colours.h5")


def test_the_feature_is_an_observation_key_of_every_demo(colours, exported):
    trial = colours.action("s2").model.trials[0]
    with h5py.File(exported, "r") as f:
        data = f["data"]
        layout = json.loads(data.attrs["state_layout"])
        assert layout["state_dim"] == 17 and layout["obs"]["object_colour"] == ["cr", "cg"]
        assert layout["state"] == list(VISION_LAYOUT.dimension_names)
        names = [name.decode() for name in f["mask/s2"][()]]
        colour = data[names[0]]["obs/object_colour"][()]
    assert np.array_equal(colour, trial[:, VISION])


def test_the_recording_reads_back_the_vision_layout_bit_for_bit(colours, exported):
    recording = read_dataset(exported)
    assert any("object_colour (N, 2) -> cr, cg" in line for line in recording.mapping)
    assert {d.states.shape[1] for d in recording.demonstrations} == {17}
    graph = recording.to_graph()
    assert graph.layout == VISION_LAYOUT and graph.decisions[0].modality == "vision"
    for name, action in colours.actions.items():
        assert np.array_equal(graph.action(name).model.mean, action.model.mean)
        assert graph.action(name).model.thresholds == action.model.thresholds


def test_a_file_without_the_feature_reads_as_the_base_layout(exported, tmp_path):
    stripped = tmp_path / "blind.h5"
    with h5py.File(exported, "r") as source, h5py.File(stripped, "w") as target:
        for key in source:
            source.copy(source[key], target, name=key)
        for attr, value in source.attrs.items():
            target.attrs[attr] = value
        for demo in target["data"].values():
            del demo["obs/object_colour"]
        del target["models"]  # the models are of the vision layout; refit from the demos
    recording = read_dataset(stripped)
    assert {d.states.shape[1] for d in recording.demonstrations} == {15}
