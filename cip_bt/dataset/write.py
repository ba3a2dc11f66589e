"""Write a task graph's trials, models and session log to one HDF5 file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.atomic import atomic_path
from cip_bt.dataset.layout import COLOUR_LAYOUT, QUAT, QUAT_ORDER, STATE_LAYOUT, state_to_obs
from cip_bt.dataset.transitions import action_attrs, env_args, next_obs, transitions
from cip_bt.graph import TaskGraph
from cip_bt.records import plain
from cip_bt.state import BASE_LAYOUT, StateLayout, layout_of_width

FORMAT = "cip_bt-demonstrations"
"""The value of ``data.attrs['cip_bt_format']``: a file written by :func:`export_dataset`."""

FORMAT_VERSION = 2
"""The version of the layout :func:`export_dataset` writes. 2 added robomimic's
transitions (``next_obs``, ``actions``, ``rewards``, ``dones``) and its integer
``env_args['type']``; :func:`~cip_bt.dataset.read_dataset` reads 1 and 2."""

READS_VERSIONS = (1, 2)
"""The versions of cip_bt's own layout :func:`~cip_bt.dataset.read_dataset` reads."""

_COMPRESSION = {"compression": "gzip", "compression_opts": 4, "shuffle": True}


def require_h5py():
    """Import h5py, or raise ImportError saying how to install it."""
    try:
        import h5py
    except ImportError:
        raise ImportError(
            "reading and writing demonstration files needs h5py: pip install 'cip-bt[hdf5]'"
        ) from None
    return h5py


def export_dataset(graph: TaskGraph, path: str | Path, *, scene: str | None = None) -> Path:
    """Write every trial of every action of ``graph``, its models and edits to ``path``.

    The file is written next to ``path`` under a temporary name and renamed into place,
    so an existing file stays intact until the new one is complete.

    Args:
        graph: the task graph.
        path: the HDF5 file to write.
        scene: the scene the graph was taught in (``env_args['env_name']``); the
            graph's name by default.

    Returns:
        The path written.
    """
    h5py = require_h5py()
    if not isinstance(graph, TaskGraph):
        raise TypeError(f"graph must be a TaskGraph, got {type(graph).__name__}")
    graph.validate()
    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as handle:
        _write(handle, graph, scene or graph.name)
    return path


def _write(handle: Any, graph: TaskGraph, scene: str) -> None:
    from cip_bt import __version__

    data = handle.create_group("data")
    mask = handle.create_group("mask")
    models = handle.create_group("models")
    demos: dict[str, list[str]] = {}
    total = 0
    index = 0
    rate = None
    for action in graph.actions.values():
        model = action.model
        rate = float(model.rate_hz)
        names = []
        for trial, states in enumerate(model.trials):
            name = f"demo_{index}"
            index += 1
            _write_demo(data.create_group(name), states, action.name, trial, rate)
            names.append(name)
            total += len(states)
        demos[action.name] = names
        mask.create_dataset(action.name, data=np.array(names, dtype="S"))
        group = models.create_group(action.name)
        for key, value in model.to_arrays().items():
            if key == "trials":
                continue  # the trials are the demos named in the mask
            array = np.asarray(value)
            options = _COMPRESSION if array.ndim >= 2 else {}
            group.create_dataset(key, data=array, **options)
    attrs = data.attrs
    attrs["total"] = total
    attrs["env_args"] = json.dumps(env_args(scene, rate))
    attrs["cip_bt_format"] = FORMAT
    attrs["cip_bt_format_version"] = FORMAT_VERSION
    attrs["cip_bt_version"] = __version__
    attrs["state_layout"] = json.dumps(_layout(graph.layout))
    attrs["quat_order"] = QUAT_ORDER
    attrs["graph"] = json.dumps(plain(_describe(graph, demos)))
    attrs["edits"] = json.dumps(plain([e.to_dict() for e in graph.edits]))


def _write_demo(group: Any, states: np.ndarray, action: str, trial: int, rate: float) -> None:
    observations = state_to_obs(states)
    for name, values in (("obs", observations), ("next_obs", next_obs(observations))):
        obs = group.create_group(name)
        for key, value in values.items():
            obs.create_dataset(key, data=value, **_COMPRESSION)
        obs[QUAT].attrs["quat_order"] = QUAT_ORDER
    for key, value in transitions(states).items():
        group.create_dataset(key, data=value, **(_COMPRESSION if value.ndim == 2 else {}))
    group["actions"].attrs.update(action_attrs())
    group.attrs["num_samples"] = len(states)
    group.attrs["action"] = action
    group.attrs["trial"] = trial
    group.attrs["rate_hz"] = rate
    group.attrs["quat_order"] = QUAT_ORDER
    group.attrs["state_layout"] = json.dumps(_layout(layout_of_width(states.shape[1])))


def _layout(layout: StateLayout) -> dict[str, Any]:
    obs = STATE_LAYOUT if layout == BASE_LAYOUT else {**STATE_LAYOUT, **COLOUR_LAYOUT}
    return {
        "state_dim": layout.dim,
        "state": list(layout.dimension_names),
        "quaternion": f"scalar-first (qw, qx, qy, qz) in the state; {QUAT_ORDER} in {QUAT}",
        "obs": obs,
    }



def _describe(graph: TaskGraph, demos: dict[str, list[str]]) -> dict[str, Any]:
    return {
        "name": graph.name,
        "revision": graph.revision,
        "parameters": dict(graph.parameters),
        "nodes": [node.to_dict() for node in graph.nodes.values()],
        "actions": [{**a.to_dict(), "demos": demos[a.name]} for a in graph.actions.values()],
    }
