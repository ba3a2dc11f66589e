"""Read demonstration files: cip_bt's own, and robomimic-style files from elsewhere.

The file is not trusted (:mod:`cip_bt.dataset.access`): every object is reached link by
link and checked for its kind, every size it declares is checked against the limits
(:mod:`cip_bt.dataset.limits`) before it is read, and whatever is malformed ends in
:class:`~cip_bt.errors.DatasetError` naming the file and the key.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.dataset.access import FileAccess
from cip_bt.dataset.attributes import integer, json_value, number, text
from cip_bt.dataset.described import check_description, check_edits
from cip_bt.dataset.layout import (
    COLOUR,
    FORCE_KEY,
    GRASP,
    POS,
    QPOS,
    QUAT,
    TORQUE_KEY,
    WIDTH,
    WRENCH_KEY,
    ObsMapping,
    check_fill,
    resolve_mapping,
)
from cip_bt.dataset.limits import DEFAULT_LIMITS, DatasetLimits, check_count
from cip_bt.dataset.recording import Demonstration, Recording
from cip_bt.dataset.resample import METHOD, resample, resampled_length
from cip_bt.dataset.write import FORMAT, READS_VERSIONS, require_h5py
from cip_bt.errors import DatasetError
from cip_bt.state import CONTROL_RATE_HZ, check_states

DEFAULT_ACTION = "s1"
"""The action that demos of a file naming no actions belong to."""

_DEMO = re.compile(r"^demo_(\d{1,9})$")
_MAPPED = (POS, QUAT, WRENCH_KEY, WIDTH, GRASP, QPOS, FORCE_KEY, TORQUE_KEY, COLOUR)


def read_dataset(
    path: str | Path,
    *,
    fill: Mapping[str, float] | None = None,
    rate_hz: float | None = None,
    allow_external: bool = False,
    external_root: str | Path | None = None,
    limits: DatasetLimits | None = None,
) -> Recording:
    """Read a demonstration file written by :func:`~cip_bt.dataset.export_dataset`, or laid
    out like it.

    Trials recorded at another rate than 50 Hz are resampled to it
    (:mod:`cip_bt.dataset.resample`) and :attr:`Recording.mapping` says so.

    Args:
        path: the HDF5 file.
        fill: constants for dimensions no observation key provides, e.g.
            ``{"wrench": 0.0, "h": -1.0}`` (see :data:`~cip_bt.dataset.layout.FILLABLE`).
        rate_hz: the sample rate of a file that states none.
        allow_external: follow external links, external storage and virtual datasets,
            which are refused otherwise; even then only into ``external_root``.
        external_root: the folder they may lead into; the file's own by default.
        limits: sizes, counts and depths the file may declare (:data:`DEFAULT_LIMITS`).

    Raises:
        DatasetError: not an HDF5 file, no demos, a needed key missing or malformed, data
            outside the file, a limit exceeded; the message names the file and key.
    """
    h5py = require_h5py()
    path = Path(path)
    limits = DEFAULT_LIMITS if limits is None else limits
    if not isinstance(limits, DatasetLimits):
        raise TypeError(f"limits must be DatasetLimits, got {type(limits).__name__}")
    if not path.is_file():
        raise DatasetError(f"{path}: no such file")
    root = Path(external_root) if external_root is not None else None
    try:
        fill = check_fill(fill)
        with FileAccess(
            h5py, path, limits=limits, allow_external=allow_external, external_root=root
        ) as access:
            return _read(access, fill, rate_hz)
    except OSError as exc:
        raise DatasetError(f"{path}: not a readable HDF5 file ({exc})") from None
    except DatasetError:
        raise
    except ValueError as exc:
        raise DatasetError(str(exc) if str(path) in str(exc) else f"{path}: {exc}") from None


def _read(access: FileAccess, fill: dict[str, float], rate_hz: float | None) -> Recording:
    path, limits = access.path, access.limits
    if access.group("data", missing_ok=True) is None:
        raise DatasetError(f"{path}: no 'data' group (robomimic's layout keeps demos there)")
    _check_version(access)
    members = access.members("data", limit=limits.max_demos, name="max_demos")
    names = sorted((k for k in members if _DEMO.match(k)), key=lambda k: int(k[5:]))
    if not names:
        raise DatasetError(f"{path}: 'data' holds no demo_<k> groups")
    env_args = json_value(access, "data", "env_args", kind=dict) or {}
    graph = json_value(access, "data", "graph", kind=dict)
    edits = json_value(access, "data", "edits", kind=list) or []
    check_edits(edits, f"{path}: data.attrs['edits']")
    shapes = _shapes(access, names[0])
    first = f"data/{names[0]}/obs"
    quat_order = None
    if QUAT in shapes:
        quat_order = text(access, f"{first}/{QUAT}", "quat_order")
    mapping = resolve_mapping(
        shapes,
        quat_order=quat_order or text(access, "data", "quat_order"),
        fill=fill,
        where=f"{path}: {first}",
    )
    default_rate = _rate(env_args, rate_hz, path)
    lengths = _lengths(access, names, mapping, default_rate)
    known = {a["name"] for a in graph["actions"]} if _has_actions(graph) else None
    demos = [
        _demo(access, name, index, mapping, default_rate, known, lengths[name])
        for index, name in enumerate(names)
    ]
    if graph is not None:
        check_description(graph, f"{path}: data.attrs['graph']", (d.action for d in demos))
    lines = mapping.lines + _unread(access, names[0])
    models = _models(access)
    resampled = [d for d in demos if d.recorded_hz is not None]
    if resampled:
        lines += (_resampled_line(resampled),)
        if models:
            lines += ("stored models not used: the trials were resampled, each action is "
                      "encoded again",)
            models = {}
    return Recording(
        path=path,
        demonstrations=tuple(demos),
        env_args=env_args,
        graph=graph,
        edits=tuple(edits),
        models=models,
        mapping=lines,
        limits=limits,
    )


def _check_version(access: FileAccess) -> None:
    if text(access, "data", "cip_bt_format") != FORMAT:
        return
    version = integer(access, "data", "cip_bt_format_version")
    if version not in READS_VERSIONS:
        raise DatasetError(
            f"{access.path}: data.attrs['cip_bt_format_version'] is {version}; this cip_bt "
            f"reads {', '.join(map(str, READS_VERSIONS))}"
        )


def _has_actions(graph: dict[str, Any] | None) -> bool:
    return (
        graph is not None
        and isinstance(graph.get("actions"), list)
        and all(isinstance(a, dict) and isinstance(a.get("name"), str) for a in graph["actions"])
    )


def _shapes(access: FileAccess, name: str) -> dict[str, tuple[int, ...]]:
    """The shapes of the first demo's observations: the keys read must be numeric data."""
    obs = f"data/{name}/obs"
    if access.group(obs, missing_ok=True) is None:
        raise DatasetError(f"{access.path}: data/{name} has no 'obs' group")
    shapes = {}
    for key in access.members(obs):
        if key in _MAPPED:
            shapes[key] = access.shape(f"{obs}/{key}")
        else:  # never read: anything may be there
            shapes[key] = ()
    return shapes


def _lengths(access, names, mapping: ObsMapping, default_rate) -> dict[str, int]:
    """Each demo's samples, checked against the limits before any data is read."""
    limits = access.limits
    lengths: dict[str, int] = {}
    total = 0
    for name in names:
        where = f"data/{name}"
        n = integer(access, where, "num_samples", minimum=1)
        if n is None:  # a foreign file: the length of its first mapped key
            key = mapping.keys[0] if mapping.keys else POS
            n = (access.shape(f"{where}/obs/{key}") or (0,))[0]
        rate = number(access, where, "rate_hz") or default_rate or CONTROL_RATE_HZ
        n_read = max(n, resampled_length(n, rate, CONTROL_RATE_HZ))
        check_count(n_read, limits.max_samples, name="max_samples", where=f"{access.path}: {where}")
        total += n_read
        check_count(
            total, limits.max_total_samples, name="max_total_samples", where=str(access.path)
        )
        lengths[name] = n
    return lengths


def _demo(access, name, index, mapping: ObsMapping, rate, known, n: int) -> Demonstration:
    where = f"data/{name}"
    here = f"{access.path}: {where}"
    if access.group(f"{where}/obs", missing_ok=True) is None:
        raise DatasetError(f"{access.path}: data/{name} has no 'obs' group")
    arrays = {}
    for key in mapping.keys:
        at = f"{where}/obs/{key}"
        if not access.has(at):
            raise DatasetError(f"{here}/obs: no {key!r} (data/demo_0 has it)")
        shape = access.shape(at)
        width = mapping.width(key)
        if len(shape) != 2 or shape[1] != width:
            raise DatasetError(f"{here}/obs/{key}: expected shape (N, {width}), got {shape}")
        if shape[0] != n:
            raise DatasetError(f"{here}/obs/{key}: {shape[0]} samples, num_samples says {n}")
        arrays[key] = np.asarray(access.read(at), dtype=np.float64)
    states = mapping.states(arrays, n)
    # validates only: the stored values stay bit for bit
    check_states(states, name=f"{here}/obs", layout=mapping.layout)
    demo_rate = number(access, where, "rate_hz") or rate
    if demo_rate is None:
        raise DatasetError(
            f"{here}: no sample rate (attrs 'rate_hz', or env_args.env_kwargs.control_freq); "
            "give it (rate_hz=, --rate HZ)"
        )
    recorded = None
    if demo_rate != CONTROL_RATE_HZ:
        resampled = resample(states, demo_rate, CONTROL_RATE_HZ)
        states = check_states(resampled, name=f"{here}/obs", layout=mapping.layout)
        recorded = demo_rate
    action = text(access, where, "action") or DEFAULT_ACTION
    if known is not None and action not in known:
        raise DatasetError(f"{here}: attrs['action'] {action!r} is not an action of the graph")
    trial = integer(access, where, "trial")
    return Demonstration(
        name=name,
        action=action,
        trial=index if trial is None else trial,
        states=states,
        rate_hz=CONTROL_RATE_HZ,
        recorded_hz=recorded,
    )


def _models(access: FileAccess) -> dict[str, dict[str, np.ndarray]]:
    if access.group("models", missing_ok=True) is None:
        return {}
    return {
        action: {
            key: access.read(f"models/{action}/{key}")
            for key in access.members(f"models/{action}")
        }
        for action in access.members("models")
    }


def _unread(access: FileAccess, name: str) -> tuple[str, ...]:
    """A line naming a demo's members besides ``obs`` (robomimic's actions, rewards...)."""
    other = sorted(key for key in access.members(f"data/{name}") if key != "obs")
    if not other:
        return ()
    return (f"not read: {', '.join(other)} (cip_bt learns from observations)",)


def _resampled_line(demos: list[Demonstration]) -> str:
    rates = sorted({d.recorded_hz for d in demos if d.recorded_hz is not None})
    which = demos[0].name if len(demos) == 1 else f"{len(demos)} demos ({demos[0].name}...)"
    return (
        f"resampled: {which} recorded at {', '.join(f'{r:g}' for r in rates)} Hz, "
        f"now {CONTROL_RATE_HZ:g} Hz on the same time span; {METHOD}"
    )


def _rate(env_args: dict[str, Any], rate_hz: float | None, path: Path) -> float | None:
    if rate_hz is not None:
        if isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float)):
            raise TypeError(f"rate_hz must be a number, got {type(rate_hz).__name__}")
        if not np.isfinite(rate_hz) or rate_hz <= 0:
            raise ValueError(f"rate_hz must be a positive rate, got {rate_hz}")
        return float(rate_hz)
    kwargs = env_args.get("env_kwargs")
    kwargs = {} if kwargs is None else kwargs
    if not isinstance(kwargs, dict):
        raise DatasetError(f"{path}: data.attrs['env_args'].env_kwargs: expected an object")
    for key in ("rate_hz", "control_freq"):
        value = kwargs.get(key)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not np.isfinite(value) or value <= 0:
                raise DatasetError(
                    f"{path}: data.attrs['env_args'].env_kwargs.{key}: expected a positive "
                    f"rate, got {value!r}"
                )
            return float(value)
    return None
