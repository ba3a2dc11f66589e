"""A trial as robomimic's transitions: ``next_obs``, ``actions``, ``rewards``, ``dones``.

robomimic trains on transitions (observation, action, reward, done, next observation).
cip_bt records states only, so the transitions are derived from a trial as the task
tree would run it: the action of step ``t`` is the setpoint the tracker commands at
that step, the next sample (the last step commands itself); the reward is 1 at the
trial's last step and 0 before (robomimic's sparse convention: the trial reached its
end); ``done`` is 1 at the last step. ``env_args`` is written in the form robomimic's
``FileUtils.get_env_metadata_from_dataset`` returns and its environment helpers read.

:data:`SEQUENCE_DATASET_READS` lists what robomimic 0.3.0's ``SequenceDataset`` and the
helpers its training script calls read from a file, so a test can check a file without
robomimic installed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cip_bt.state import DIMENSION_NAMES

ROBOMIMIC_ENV_TYPE = 2
"""``env_args['type']``: robomimic's ``EnvType.GYM_TYPE``, its type for an environment
that is not robosuite's or iGibson's. robomimic cannot create cip_bt's PyBullet scene:
train with rollouts off (``config.experiment.rollout.enabled = False``)."""

ACTION_QUAT_ORDER = "wxyz"
"""The quaternion order of ``actions``: the state's, as the tracker commands it."""

SEQUENCE_DATASET_READS: dict[str, str] = {
    "data": "group; every member is a demo named demo_<int> (dataset.py: int(elem[5:]))",
    "data.attrs['env_args']": "JSON {'env_name': str, 'type': int, 'env_kwargs': dict} "
    "(file_utils.get_env_metadata_from_dataset, env_utils.get_env_type)",
    "data/<demo>.attrs['num_samples']": "int, the demo's length (dataset.load_demo_info)",
    "data/<demo>/obs/<key>": "(N, ...) per observation key (dataset.load_dataset_in_memory)",
    "data/<demo>/next_obs/<key>": "(N, ...) per observation key, with load_next_obs=True",
    "data/<demo>/actions": "(N, A); A is the action dimension "
    "(file_utils.get_shape_metadata_from_dataset: actions.shape[1])",
    "data/<demo>/rewards": "(N,), a default dataset key (config.train.dataset_keys)",
    "data/<demo>/dones": "(N,), a default dataset key (config.train.dataset_keys)",
    "mask/<filter>": "demo names as bytes (filter_by_attribute, hdf5_filter_key)",
}
"""What robomimic 0.3.0 reads from a dataset with its defaults, and where."""


def transitions(states: np.ndarray) -> dict[str, np.ndarray]:
    """The ``actions``, ``rewards`` and ``dones`` of one trial (N, 15).

    ``actions[t]`` is what :class:`~cip_bt.behaviours.TrackAction` commands at step
    ``t`` when tracking this trial: sample ``t + 1``, and at the last step the last
    sample; the 15 commanded columns of the state's layout (quaternion w first; a
    camera's feature is sensed, never commanded).
    """
    x = np.asarray(states, dtype=np.float64)
    n = len(x)
    actions = np.concatenate([x[1:], x[-1:]], axis=0)[:, : len(DIMENSION_NAMES)]
    rewards = np.zeros(n, dtype=np.float64)
    dones = np.zeros(n, dtype=np.int64)
    rewards[-1] = 1.0
    dones[-1] = 1
    return {"actions": actions, "rewards": rewards, "dones": dones}


def next_obs(obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each observation one step on; the last step's next observation is itself."""
    return {key: np.concatenate([value[1:], value[-1:]], axis=0) for key, value in obs.items()}


def action_attrs() -> dict[str, str]:
    """The attributes of ``actions``: its columns and quaternion order, for a person."""
    return {
        "columns": ", ".join(DIMENSION_NAMES),
        "quat_order": ACTION_QUAT_ORDER,
        "meaning": "the setpoint the tracker commands at this step: the next sample",
    }


def env_args(scene: str, rate_hz: float | None) -> dict[str, Any]:
    """``data.attrs['env_args']``: robomimic's three keys; cip_bt's own in env_kwargs."""
    return {
        "env_name": scene,
        "type": ROBOMIMIC_ENV_TYPE,
        "env_kwargs": {"scene": scene, "rate_hz": rate_hz, "simulator": "cip_bt (PyBullet)"},
    }
