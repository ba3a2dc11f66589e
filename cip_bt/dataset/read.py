"""Read demonstration files: cip_bt's own, and robomimic-style files from elsewhere."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.dataset.layout import QUAT, ObsMapping, check_fill, resolve_mapping
from cip_bt.dataset.write import FORMAT, FORMAT_VERSION, require_h5py
from cip_bt.errors import DatasetError, GraphError
from cip_bt.graph import Action, Edit, Node, TaskGraph
from cip_bt.learning import ActionModel
from cip_bt.robot import CONTROL_RATE_HZ
from cip_bt.state import check_states

DEFAULT_ACTION = "s1"
"""The action that demos of a file naming no actions belong to."""

_DEMO = re.compile(r"^demo_(\d+)$")


@dataclass(frozen=True)
class Demonstration:
    """One trial of a file.

    Attributes:
        name: its group, e.g. ``demo_0``.
        action: the action it is a trial of.
        trial: its index among that action's trials.
        states: the series (N, 15), :mod:`cip_bt.state`'s layout ((N, 17) with the
            camera's feature, the vision layout).
        rate_hz: its sample rate.
    """

    name: str
    action: str
    trial: int
    states: np.ndarray = field(repr=False)
    rate_hz: float


@dataclass(frozen=True)
class Recording:
    """What a demonstration file holds.

    Attributes:
        path: the file.
        demonstrations: every trial, in the file's demo order.
        env_args: ``data.attrs['env_args']`` (robomimic's environment metadata).
        graph: the task graph's structure as recorded (``data.attrs['graph']``), or None.
        edits: the session log, the graph's edits (``data.attrs['edits']``).
        models: per action the model arrays other than the trials (``models/<action>``).
        mapping: which observation key became which state dimension, one line each.
    """

    path: Path
    demonstrations: tuple[Demonstration, ...]
    env_args: dict[str, Any]
    graph: dict[str, Any] | None
    edits: tuple[dict[str, Any], ...]
    models: Mapping[str, Mapping[str, np.ndarray]]
    mapping: tuple[str, ...]

    @property
    def scene(self) -> str | None:
        """The scene (robomimic's ``env_name``) the demonstrations were recorded in."""
        name = self.env_args.get("env_name")
        return str(name) if name is not None else None

    @property
    def exact(self) -> bool:
        """Whether every action's model is stored, so importing restores it bit for bit."""
        return self.graph is not None and all(a in self.models for a in self.actions())

    def actions(self) -> dict[str, list[Demonstration]]:
        """The trials of each action, in trial order; actions in the order first met."""
        out: dict[str, list[Demonstration]] = {}
        for demo in self.demonstrations:
            out.setdefault(demo.action, []).append(demo)
        for demos in out.values():
            demos.sort(key=lambda d: d.trial)
        return out

    def first_demonstration(self) -> np.ndarray:
        """The first demonstration of the task, (N, 15).

        For a recorded task graph: the first trial of the first action, continued
        through every decision state or merge node that split it (``s1A`` then ``s1B``
        for ``s1``), so splits made later give back the whole demonstration. Otherwise
        ``demo_0``.
        """
        if self.graph is None:
            return self.demonstrations[0].states.copy()
        trials = self.actions()
        actions = {a["name"]: a for a in self.graph["actions"]}
        nodes = {n["id"]: n for n in self.graph["nodes"]}
        current = next(a for a in actions.values() if nodes[a["source"]]["kind"] == "start")
        parts = []
        seen = set()
        while current["name"] not in seen:  # a split's tail may lead back in a loop
            seen.add(current["name"])
            parts.append(trials[current["name"]][0].states)
            node = nodes[current["target"]]
            if node["kind"] not in ("decision", "merge"):
                break
            tail = f"{node['split_action']}B"
            if tail not in actions or actions[tail]["source"] != node["id"]:
                break
            current = actions[tail]
        return np.concatenate(parts)

    def to_graph(
        self,
        *,
        refit: bool = False,
        seed: int = 0,
        components_per_second: float | None = None,
    ) -> TaskGraph:
        """The task graph these demonstrations encode.

        With the models stored (:attr:`exact`) and ``refit`` False, every model is
        rebuilt from its stored arrays and the recorded trials: the graph equals the
        exported one bit for bit. Otherwise each action is encoded again with
        :meth:`ActionModel.fit` on its trials (DTW re-aligns every trial but the first,
        so the models differ from the exported ones); the recorded structure (nodes,
        actions, revision, edits) is kept. A file without a recorded graph must hold
        the trials of one action: it becomes start -> s1 -> end.

        Args:
            refit: encode every action again even when its model is stored.
            seed: the random state of a fit (a stored model's own seed wins).
            components_per_second: GMM components per second of a fit; a stored
                model's own value, else :meth:`ActionModel.fit`'s default (the
                paper's one per second). ``cip-bt dataset import`` passes a teaching
                session's value.
        """
        actions = self.actions()
        fitted = {
            name: self._model(name, demos, refit, seed, components_per_second)
            for name, demos in actions.items()
        }
        if self.graph is None:
            if len(fitted) != 1:
                raise DatasetError(
                    f"{self.path}: demos name {len(fitted)} actions ({', '.join(fitted)}) "
                    "but data has no 'graph' attribute saying how they connect"
                )
            ((name, model),) = fitted.items()
            return TaskGraph.from_action(model, name, task_name=self.scene or "task")
        return _graph(self.path, self.graph, self.edits, fitted)

    def _model(
        self,
        name: str,
        demos: list[Demonstration],
        refit: bool,
        seed: int,
        components_per_second: float | None,
    ) -> ActionModel:
        stored = self.models.get(name)
        trials = [d.states for d in demos]
        where = f"{self.path}: action {name!r}"
        try:
            if stored is not None and not refit and self.graph is not None:
                return ActionModel.from_arrays({**stored, "trials": np.stack(trials)})
            params: dict[str, Any] = {"rate_hz": demos[0].rate_hz, "seed": seed}
            if components_per_second is not None:
                params["components_per_second"] = components_per_second
            if stored is not None:
                params.update(
                    components_per_second=float(stored["components_per_second"]),
                    seed=int(stored["seed"]),
                    noise_floor=np.asarray(stored["noise_floor"]),
                )
            return ActionModel.fit(trials, **params)
        except (ValueError, KeyError) as exc:
            raise DatasetError(f"{where} ({', '.join(d.name for d in demos)}): {exc}") from None


def read_dataset(
    path: str | Path,
    *,
    fill: Mapping[str, float] | None = None,
    rate_hz: float | None = None,
) -> Recording:
    """Read a demonstration file written by :func:`export_dataset` or laid out like it.

    Args:
        path: the HDF5 file.
        fill: constants for dimensions no observation key provides, e.g.
            ``{"wrench": 0.0, "h": -1.0}`` (see :data:`~cip_bt.dataset.layout.FILLABLE`).
        rate_hz: the sample rate of a file that states none.

    Raises:
        DatasetError: not an HDF5 file, no demos, a needed key missing or malformed,
            a rate other than the control rate; the message names the file and key.
    """
    h5py = require_h5py()
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: no such file")
    try:
        fill = check_fill(fill)
        with h5py.File(path, "r") as handle:
            return _read(handle, path, fill, rate_hz)
    except OSError as exc:
        raise DatasetError(f"{path}: not a readable HDF5 file ({exc})") from None
    except DatasetError:
        raise
    except ValueError as exc:
        raise DatasetError(str(exc) if str(path) in str(exc) else f"{path}: {exc}") from None


def _read(handle: Any, path: Path, fill: dict[str, float], rate_hz: float | None) -> Recording:
    if "data" not in handle:
        raise DatasetError(f"{path}: no 'data' group (robomimic's layout keeps demos there)")
    data = handle["data"]
    if data.attrs.get("cip_bt_format") == FORMAT:
        version = int(data.attrs.get("cip_bt_format_version", -1))
        if version != FORMAT_VERSION:
            raise DatasetError(
                f"{path}: data.attrs['cip_bt_format_version'] is {version}; this cip_bt "
                f"reads {FORMAT_VERSION}"
            )
    names = sorted((k for k in data if _DEMO.match(k)), key=lambda k: int(k[5:]))
    if not names:
        raise DatasetError(f"{path}: 'data' holds no demo_<k> groups")
    env_args = _json(data.attrs, "env_args", path, default={})
    graph = _json(data.attrs, "graph", path, default=None)
    edits = _json(data.attrs, "edits", path, default=[])
    first = _obs(data, names[0], path)
    quat_order = _text(first[QUAT].attrs.get("quat_order") or data.attrs.get("quat_order"))
    mapping = resolve_mapping(
        {k: first[k].shape for k in first},
        quat_order=quat_order,
        fill=fill,
        where=f"{path}: data/{names[0]}/obs",
    )
    default_rate = _rate(env_args, rate_hz)
    demos = [
        _demo(data, name, index, path, mapping, default_rate, graph)
        for index, name in enumerate(names)
    ]
    models = {}
    if "models" in handle:
        models = {
            action: {key: group[key][()] for key in group}
            for action, group in handle["models"].items()
        }
    return Recording(
        path=path,
        demonstrations=tuple(demos),
        env_args=env_args,
        graph=graph,
        edits=tuple(edits),
        models=models,
        mapping=mapping.lines + _unread(data[names[0]]),
    )


def _demo(data, name, index, path, mapping: ObsMapping, rate, graph) -> Demonstration:
    group = data[name]
    obs = _obs(data, name, path)
    where = f"{path}: data/{name}"
    missing = [key for key in mapping.keys if key not in obs]
    if missing:
        raise DatasetError(f"{where}/obs: no {missing[0]!r} (data/demo_0 has it)")
    arrays = {key: np.asarray(obs[key][()], dtype=np.float64) for key in mapping.keys}
    lengths = {key: len(a) for key, a in arrays.items()}
    n = int(group.attrs.get("num_samples", next(iter(lengths.values()), 0)))
    for key, length in lengths.items():
        if length != n:
            raise DatasetError(f"{where}/obs/{key}: {length} samples, num_samples says {n}")
    states = mapping.states(arrays, n)
    check_states(states, name=f"{where}/obs", layout=mapping.layout)
    demo_rate = float(group.attrs.get("rate_hz", rate if rate is not None else np.nan))
    if not np.isfinite(demo_rate):
        raise DatasetError(
            f"{where}: no sample rate (attrs 'rate_hz', or env_args.env_kwargs.control_freq); "
            "give it (rate_hz=, --rate HZ)"
        )
    if demo_rate != CONTROL_RATE_HZ:
        raise DatasetError(
            f"{where}: recorded at {demo_rate:g} Hz; cip_bt tracks one sample per "
            f"{CONTROL_RATE_HZ:g} Hz tick, so resample the trials to {CONTROL_RATE_HZ:g} Hz first"
        )
    action = _text(group.attrs.get("action")) or DEFAULT_ACTION
    if graph is not None and action not in {a.get("name") for a in graph.get("actions", [])}:
        raise DatasetError(f"{where}: attrs['action'] {action!r} is not an action of the graph")
    trial = int(group.attrs.get("trial", index))
    return Demonstration(name=name, action=action, trial=trial, states=states, rate_hz=demo_rate)


def _unread(demo) -> tuple[str, ...]:
    """A line naming a demo's datasets besides ``obs`` (robomimic's actions, rewards...)."""
    other = sorted(key for key in demo if key != "obs")
    return (f"not read: {', '.join(other)} (cip_bt learns from observations)",) if other else ()


def _obs(data, name: str, path: Path):
    group = data[name]
    if "obs" not in group:
        raise DatasetError(f"{path}: data/{name} has no 'obs' group")
    return group["obs"]


def _rate(env_args: dict[str, Any], rate_hz: float | None) -> float | None:
    if rate_hz is not None:
        return float(rate_hz)
    kwargs = env_args.get("env_kwargs") or {}
    for key in ("rate_hz", "control_freq"):
        if isinstance(kwargs.get(key), (int, float)):
            return float(kwargs[key])
    return None


def _text(value: Any) -> str | None:
    if value is None:
        return None
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def _json(attrs, key: str, path: Path, *, default: Any) -> Any:
    if key not in attrs:
        return default
    try:
        return json.loads(_text(attrs[key]) or "")
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: data.attrs[{key!r}] is not JSON ({exc})") from None


def _graph(
    path: Path,
    described: dict[str, Any],
    edits: tuple[dict[str, Any], ...],
    models: dict[str, ActionModel],
) -> TaskGraph:
    where = f"{path}: data.attrs['graph']"
    try:
        nodes = [Node.from_dict(n) for n in described["nodes"]]
        actions = [Action.from_dict(a, models[a["name"]]) for a in described["actions"]]
        log = [Edit.from_dict(e) for e in edits]
        return TaskGraph(
            nodes,
            actions,
            name=described["name"],
            parameters=described["parameters"],
            revision=described["revision"],
            edits=log,
        )
    except KeyError as exc:
        raise DatasetError(f"{where}: missing field {exc} (or an action without demos)") from None
    except (TypeError, GraphError) as exc:
        raise DatasetError(f"{where}: {exc}") from None
