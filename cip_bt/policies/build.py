"""The policies of a compiled tree: the task's tree in a :class:`PolicySelector` with a
policy behaviour for each policy in use (see :mod:`cip_bt.behaviours.at_anomaly`).

A task whose policy is ``hold`` everywhere compiles to its tree alone, as ever: the
guard already holds the robot where the monitor fired.
"""

from __future__ import annotations

import py_trees

from cip_bt.behaviours import PolicySelector, RejectAndContinue, Retreat, TaskBoard
from cip_bt.graph import TaskGraph
from cip_bt.policies.spec import TaskPolicies
from cip_bt.robot import Robot


def with_policies(
    root: py_trees.behaviour.Behaviour,
    graph: TaskGraph,
    policies: TaskPolicies | None,
    *,
    robot: Robot,
    board: TaskBoard,
) -> py_trees.behaviour.Behaviour:
    """``root`` alone when every action holds, else ``PolicySelector[root, policies]``.

    Raises:
        GraphError: the policies name an action the graph neither has nor had.
    """
    if policies is None:
        return root
    chosen = policies.resolve(graph)
    goals = policies.goals(graph)
    means = {name: action.model.mean for name, action in graph.actions.items()}
    common = {"robot": robot, "board": board, "means": means, "poses": goals,
              "limits": policies.limits}
    children: list[py_trees.behaviour.Behaviour] = [root]
    retreat = [name for name, policy in chosen.items() if policy == "retreat"]
    reject = [name for name, policy in chosen.items() if policy == "reject"]
    if reject:
        children.append(RejectAndContinue(
            f"reject to {policies.reject_to}", actions=reject, reject=policies.reject_to,
            **common,
        ))
    if retreat:
        children.append(Retreat(
            f"retreat to {policies.retreat_to}", actions=retreat, pose=policies.retreat_to,
            **common,
        ))
    if len(children) == 1:
        return root
    return PolicySelector(f"{graph.name} at anomalies", children=children)
