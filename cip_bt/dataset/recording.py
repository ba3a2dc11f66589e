"""What a demonstration file holds, read: a :class:`Recording` of :class:`Demonstration` trials.

A recording gives the task graph back (:meth:`Recording.to_graph`: restored exactly
from stored models, or encoded again) and the first demonstration of the task
(:meth:`Recording.first_demonstration`, for ``cip-bt teach --from-dataset``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.dataset.limits import DEFAULT_LIMITS, DatasetLimits, check_count
from cip_bt.errors import DatasetError
from cip_bt.graph import Action, Edit, Node, TaskGraph
from cip_bt.learning import ActionModel


@dataclass(frozen=True)
class Demonstration:
    """One trial of a file.

    Attributes:
        name: its group, e.g. ``demo_0``.
        action: the action it is a trial of.
        trial: its index among that action's trials.
        states: the series (N, 15), :mod:`cip_bt.state`'s layout ((N, 17) with the
            camera's feature, the vision layout).
        rate_hz: the sample rate of ``states``.
        recorded_hz: the rate the file holds it at, when that was another and
            ``states`` were resampled; None otherwise.
    """

    name: str
    action: str
    trial: int
    states: np.ndarray = field(repr=False)
    rate_hz: float
    recorded_hz: float | None = None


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
        mapping: which observation key became which state dimension, one line each,
            and a line for trials resampled to the control rate.
        limits: the limits the file was read with; an encoding checks its work too.
    """

    path: Path
    demonstrations: tuple[Demonstration, ...]
    env_args: dict[str, Any]
    graph: dict[str, Any] | None
    edits: tuple[dict[str, Any], ...]
    models: Mapping[str, Mapping[str, np.ndarray]]
    mapping: tuple[str, ...]
    limits: DatasetLimits = DEFAULT_LIMITS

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
        # read_dataset checked the description: an action leaves the one start node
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
            for demo in demos[1:]:  # DTW aligns each trial onto the first: len x len cells
                check_count(len(demo.states) * len(trials[0]), self.limits.max_fit_cells,
                            name="max_fit_cells", where=f"{where}, {demo.name}")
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
        except DatasetError:
            raise
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            # the stored arrays are the file's: any of them may be of the wrong kind
            names = ", ".join(d.name for d in demos)
            raise DatasetError(f"{where} ({names}): {type(exc).__name__}: {exc}") from None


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
    except (TypeError, ValueError) as exc:  # GraphError is a ValueError
        raise DatasetError(f"{where}: {exc}") from None
