"""Recorded demonstrations in HDF5, laid out as robomimic lays out its datasets.

:func:`export_dataset` writes every trial of every action of a task graph, the action
models and the session log (the graph's edits) to one file; :func:`read_dataset` reads
such a file, or a robomimic-style file from elsewhere, and
:meth:`Recording.to_graph` encodes a task graph from it. ``cip-bt dataset export`` and
``cip-bt dataset import`` are the command-line form; ``cip-bt teach --from-dataset``
starts a session from a file's first demonstration. Needs h5py (``cip-bt[hdf5]``).

The layout follows robomimic's "Dataset Structure" (robomimic documentation,
docs/datasets/overview.md): a ``data`` group with the attributes ``total`` (samples in
all demos) and ``env_args`` (JSON with ``env_name``, ``env_type``, ``env_kwargs``), one
group ``data/demo_<k>`` per trajectory with the attribute ``num_samples`` and an
``obs`` group holding one dataset per observation key, and a ``mask`` group of filter
keys, each a list of demo names. Observation names and conventions follow robosuite's,
which robomimic's datasets use: ``robot0_eef_pos``, ``robot0_eef_quat`` with the
quaternion scalar-last (x, y, z, w; robosuite's ``transform_utils.convert_quat``), and
``robot0_gripper_qpos`` as the two finger joint positions of the Panda hand, the first
positive and the second negative (robosuite's ``PandaGripper.init_qpos``).

What cip_bt writes::

    data                       attrs: total, env_args {env_name: scene, env_type: "cip_bt",
                                      env_kwargs: {scene, rate_hz}}, cip_bt_format,
                                      cip_bt_format_version, cip_bt_version, quat_order,
                                      state_layout, graph (JSON), edits (JSON)
      demo_<k>                 attrs: num_samples, action, trial, rate_hz, quat_order,
                                      state_layout
        obs/robot0_eef_pos       (N, 3)  x, y, z [m]
        obs/robot0_eef_quat      (N, 4)  qx, qy, qz, qw (attrs quat_order = "xyzw")
        obs/robot0_eef_wrench    (N, 6)  fx, fy, fz [N], tx, ty, tz [Nm], world frame
        obs/robot0_gripper_width (N, 1)  g, finger distance [m]
        obs/robot0_grasp         (N, 1)  h, grasp status in {-1, 0, 1}
        obs/robot0_gripper_qpos  (N, 2)  (+g/2, -g/2), for robomimic's low-dim configs
    mask/<action>              demo names (bytes) of that action's trials, in trial order
    models/<action>/<key>      the model arrays of ActionModel.to_arrays but the trials

The demos are numbered across actions in the graph's order, each action's trials in
their order (``demo_0`` is the first action's demonstration). A demo has no
``actions``, ``rewards``, ``dones`` or ``states``: cip_bt learns from measured states
alone, the command being the next state of the learned mean, so there is no separate
action signal to record (robomimic's training needs actions; derive them if you train
there). ``env_type`` is not one of robomimic's environment types: robomimic cannot
create the scene for rollouts.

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
needs a recorded grasp status. Datasets of a demo besides ``obs`` (robomimic's
``actions``, ``rewards``, ``dones``, ``states``) are not read, and the mapping says so.
Trials must be sampled at the 50 Hz control rate.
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
