"""What the robot does at an anomaly while its question waits: a task's policies.

* :mod:`~cip_bt.policies.spec`: :class:`TaskPolicies` (a default, overrides per
  action, named poses) and :class:`NamedPose`;
* :mod:`~cip_bt.policies.files`: ``policies.json`` in a graph's folder;
* :mod:`~cip_bt.policies.build`: the policy behaviours a compiled tree gets.

The behaviours themselves are :mod:`cip_bt.behaviours.at_anomaly`'s.
"""

from cip_bt.behaviours import POLICIES, PathLimits
from cip_bt.policies.build import with_policies
from cip_bt.policies.files import (
    POLICIES_FILE,
    POLICIES_VERSION,
    read_policies,
    write_policies,
)
from cip_bt.policies.spec import TAUGHT_POSES, NamedPose, TaskPolicies

__all__ = [
    "POLICIES",
    "POLICIES_FILE",
    "POLICIES_VERSION",
    "TAUGHT_POSES",
    "NamedPose",
    "PathLimits",
    "TaskPolicies",
    "read_policies",
    "with_policies",
    "write_policies",
]
