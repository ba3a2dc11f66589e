"""Recorded demonstrations in HDF5, laid out as robomimic lays out its datasets.

:func:`export_dataset` writes every trial of every action of a task graph, the action
models and the session log (the graph's edits) to one file; :func:`read_dataset` reads
such a file, or a robomimic-style file from elsewhere, and
:meth:`Recording.to_graph` encodes a task graph from it. ``cip-bt dataset export`` and
``cip-bt dataset import`` are the command-line form; ``cip-bt teach --from-dataset``
starts a session from a file's first demonstration. Needs h5py (``cip-bt[hdf5]``).

The layout follows robomimic's "Dataset Structure" (robomimic documentation,
docs/datasets/overview.md) so that robomimic 0.3.0's ``SequenceDataset`` and training
script read it with their defaults: a ``data`` group with the attributes ``total``
(samples in all demos) and ``env_args`` (JSON with ``env_name``, an integer ``type``,
``env_kwargs``), one group ``data/demo_<k>`` per trajectory with the attribute
``num_samples``, its ``obs`` and ``next_obs`` groups holding one dataset per
observation key, and its ``actions``, ``rewards`` and ``dones``; a ``mask`` group of
filter keys, each a list of demo names. Observation names and conventions follow
robosuite's, which robomimic's datasets use: ``robot0_eef_pos``, ``robot0_eef_quat``
with the quaternion scalar-last (x, y, z, w; robosuite's ``transform_utils.convert_quat``),
and ``robot0_gripper_qpos`` as the two finger joint positions of the Panda hand, the
first positive and the second negative (robosuite's ``PandaGripper.init_qpos``).

What cip_bt writes (format 2)::

    data                       attrs: total, env_args {env_name: scene, type: 2 (robomimic's
                                      GYM_TYPE), env_kwargs: {scene, rate_hz, simulator}},
                                      cip_bt_format, cip_bt_format_version, cip_bt_version,
                                      quat_order, state_layout, graph (JSON), edits (JSON)
      demo_<k>                 attrs: num_samples, action, trial, rate_hz, quat_order,
                                      state_layout
        obs/robot0_eef_pos       (N, 3)  x, y, z [m]
        obs/robot0_eef_quat      (N, 4)  qx, qy, qz, qw (attrs quat_order = "xyzw")
        obs/robot0_eef_wrench    (N, 6)  fx, fy, fz [N], tx, ty, tz [Nm], world frame
        obs/robot0_gripper_width (N, 1)  g, finger distance [m]
        obs/robot0_grasp         (N, 1)  h, grasp status in {-1, 0, 1}
        obs/robot0_gripper_qpos  (N, 2)  (+g/2, -g/2), for robomimic's low-dim configs
        next_obs/<key>                   obs one step on; the last step's is itself
        actions                  (N, 15) the setpoint the tracker commands at each step:
                                         the next sample (the last step: itself), in the
                                         state's layout (quaternion w first)
        rewards                  (N,)    1 at the last step, 0 before
        dones                    (N,)    1 at the last step, 0 before
    mask/<action>              demo names (bytes) of that action's trials, in trial order
    models/<action>/<key>      the model arrays of ActionModel.to_arrays but the trials

The demos are numbered across actions in the graph's order, each action's trials in
their order (``demo_0`` is the first action's demonstration). There are no ``states``:
a saved graph keeps the measured 15-D samples, not the simulator's state, and robomimic
reads ``states`` only to replay a demo in its own simulator, which cannot host cip_bt's
scene (nor can ``env_args`` create it: train with rollouts off). Format 1 (no
``next_obs``, ``actions``, ``rewards``, ``dones``; a text ``env_type``) is still read.

What round-trips: a file written by :func:`export_dataset` holds each action's model,
so importing it restores the graph exactly: nodes, actions, revision, parameters, edits,
and every model's trials, mean, covariances and thresholds bit for bit. With
``refit=True`` (``--refit``), or for a file without models, every action is encoded
again by ``ActionModel.fit`` on its trials; DTW then re-aligns every trial but the
first onto the first's time axis, so those trials and the models change; the graph's
structure and log are kept. A file without a recorded graph must hold one action's
trials; it becomes start -> s1 -> end.

Reading maps observation keys onto the state and reports each mapping line
(:attr:`Recording.mapping`); other keys are ignored and listed. Accepted besides
cip_bt's own: ``robot0_eef_force`` and ``robot0_eef_torque`` (N, 3) for the wrench,
``robot0_gripper_qpos`` (N, 2) for g (``qpos[:, 0] - qpos[:, 1]``), and a quaternion of
either order when ``quat_order`` says which (xyzw assumed when nothing says). Missing
wrench, g or h are refused with an error naming the file and the key, unless ``fill``
sets them to a constant (``--fill wrench=0``): a constant dimension then has only the
sensor noise floor as its spread, so on a robot whose sensor reads otherwise the first
execution stops at once with an anomaly in that modality. The grasp status also drives
the gripper (:class:`~cip_bt.robot.GripperRule` closes when h leaves -1): with ``h``
filled with -1 the gripper is never commanded to close, so a file whose task grasps
needs a recorded grasp status. Datasets of a demo besides ``obs`` are not read, and the
mapping says so. Trials at another rate than 50 Hz (robomimic's robosuite datasets are
20 Hz) are resampled to 50 Hz (:mod:`cip_bt.dataset.resample`: slerp for the
orientation, linear for the rest, h held), a mapping line says so, and stored models
are then not used.

A file is not trusted: data outside it (external storage, virtual datasets, external
links) is refused unless ``allow_external`` (and then read only inside the file's
folder), every size it declares is checked against :class:`DatasetLimits` before it is
read, and every malformed attribute, type, shape or graph ends in
:class:`~cip_bt.errors.DatasetError` naming the file and key
(:mod:`cip_bt.dataset.access`, :mod:`cip_bt.dataset.limits`, docs/datasets.md).
"""

from cip_bt.dataset.layout import FILLABLE, QUAT_ORDER, ObsMapping
from cip_bt.dataset.limits import DEFAULT_LIMITS, DatasetLimits
from cip_bt.dataset.read import read_dataset
from cip_bt.dataset.recording import Demonstration, Recording
from cip_bt.dataset.write import FORMAT, FORMAT_VERSION, export_dataset
from cip_bt.errors import DatasetError

__all__ = [
    "DEFAULT_LIMITS",
    "FILLABLE",
    "FORMAT",
    "FORMAT_VERSION",
    "QUAT_ORDER",
    "DatasetError",
    "DatasetLimits",
    "Demonstration",
    "ObsMapping",
    "Recording",
    "export_dataset",
    "read_dataset",
]
