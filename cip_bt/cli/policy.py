"""``cip-bt policy``: what a saved task does at an anomaly while its question waits.

``cip-bt policy GRAPH`` shows the policies of the graph's folder (``policies.json``;
hold everywhere without one) and what each action gets; with options it changes them
and writes the file: ``--default reject``, ``--action s2=hold`` (repeatable),
``--pose reject=0.25,-0.02,0.11`` (a position, and optionally a quaternion qw, qx, qy,
qz after it; repeatable), ``--scene conveyor`` (the scene's named poses),
``--retreat-to NAME``, ``--reject-to NAME``, ``--clearance M``, ``--speed M/S``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cip_bt.cli.common import EXIT_OK, check_scene, load
from cip_bt.errors import CliError


def cmd_policy(args: argparse.Namespace) -> int:
    """``cip-bt policy``: show, or change and save, a graph folder's policies."""
    from cip_bt.policies import POLICIES_FILE, read_policies, write_policies

    folder = Path(args.graph)
    if not folder.is_dir():
        raise CliError(f"{folder}: no such graph folder (policies live in a graph's folder)")
    graph = load(args.graph)
    policies = read_policies(folder)
    try:
        changes = _changes(args, policies)
        if changes:
            policies = policies.with_changes(**changes)
            policies.resolve(graph)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if changes:
        write_policies(folder, policies)
        print(f"wrote {folder / POLICIES_FILE}")
    print(f"{graph.name} (revision {graph.revision}): default {policies.default}; "
          f"retreat to {policies.retreat_to}, reject to {policies.reject_to}; clearance "
          f"{policies.limits.clearance:g} m, speed {policies.limits.speed:g} m/s")
    for name, policy in policies.resolve(graph).items():
        print(f"  {name:10s} {policy}")
    for name, pose in policies.poses.items():
        turn = "" if pose.orientation is None else f", orientation {list(pose.orientation)}"
        print(f"  pose {name}: position {list(pose.position)}{turn}")
    return EXIT_OK


def run_policies(args: argparse.Namespace, graph):
    """The policies ``cip-bt run`` executes with: the GRAPH folder's, its default
    replaced by ``--policy``; None (hold) for a shipped graph without ``--policy``."""
    from cip_bt.policies import TaskPolicies, read_policies

    folder = Path(args.graph)
    policies = read_policies(folder) if folder.is_dir() else TaskPolicies()
    if args.policy is None:
        return policies if policies.used() != {"hold"} else None
    try:
        policies = policies.with_changes(default=args.policy)
        policies.resolve(graph)
    except ValueError as exc:
        raise CliError(f"--policy {args.policy}: {exc}") from None
    return policies


def _changes(args: argparse.Namespace, policies) -> dict:
    from cip_bt.behaviours import PathLimits
    from cip_bt.policies import NamedPose

    changes: dict = {}
    poses = dict(policies.poses)
    if args.scene is not None:
        from cip_bt.sim.scenes import SCENES

        check_scene(args.scene)
        named = getattr(SCENES[args.scene](), "named_poses", None)
        if named is None:
            raise CliError(f"scene {args.scene} names no poses; give them with --pose")
        poses.update({k: NamedPose(v) for k, v in named().items()})
    for item in args.pose or ():
        name, values = _pair(item, "--pose", "NAME=X,Y,Z[,QW,QX,QY,QZ]")
        numbers = _numbers(values, item)
        if len(numbers) not in (3, 7):
            raise CliError(f"--pose {item!r}: 3 numbers (a position) or 7 (and a quaternion)")
        x, y, z, *turn = numbers
        quaternion = (turn[0], turn[1], turn[2], turn[3]) if turn else None
        poses[name] = NamedPose((x, y, z), quaternion)
    if poses != dict(policies.poses):
        changes["poses"] = poses
    if args.action:
        actions = dict(policies.actions)
        actions.update(_pair(item, "--action", "NAME=POLICY") for item in args.action)
        changes["actions"] = actions
    for key in ("default", "retreat_to", "reject_to"):
        if getattr(args, key) is not None:
            changes[key] = getattr(args, key)
    if args.clearance is not None or args.speed is not None:
        limits = policies.limits
        changes["limits"] = PathLimits(
            clearance=limits.clearance if args.clearance is None else args.clearance,
            speed=limits.speed if args.speed is None else args.speed,
            turn_speed=limits.turn_speed,
        )
    return changes


def _pair(item: str, option: str, shape: str) -> tuple[str, str]:
    name, sep, value = item.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise CliError(f"{option} {item!r}: expected {shape}")
    return name.strip(), value.strip()


def _numbers(text: str, item: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise CliError(f"--pose {item!r}: the values must be numbers") from None


def add_parsers(sub) -> None:
    """Add ``policy``."""
    from cip_bt.policies import POLICIES

    policy = sub.add_parser(
        "policy", help="what a saved task does at an anomaly while its question waits",
        description="Show the policies of a graph's folder (policies.json), or change and "
        "save them: hold where it stopped, retreat to a safe pose, or reject the part and "
        "continue; a default for the task, overrides per action.",
    )
    policy.add_argument("graph", help="the graph's folder")
    policy.add_argument("--default", choices=POLICIES, default=None, help="the task's policy")
    policy.add_argument("--action", action="append", metavar="NAME=POLICY",
                        help="a policy for one action (and the parts it is split into later)")
    policy.add_argument("--pose", action="append", metavar="NAME=X,Y,Z[,QW,QX,QY,QZ]",
                        help="a named pose [m]; without a quaternion the hand keeps its own")
    policy.add_argument("--scene", default=None, help="take the named poses of this scene")
    policy.add_argument("--retreat-to", default=None, metavar="NAME",
                        help="the pose retreat goes to (start, or a named pose)")
    policy.add_argument("--reject-to", default=None, metavar="NAME",
                        help="the pose where reject lets the part go")
    policy.add_argument("--clearance", type=float, default=None, metavar="M",
                        help="the height safe paths cross at [m]")
    policy.add_argument("--speed", type=float, default=None, metavar="M/S",
                        help="the largest speed along safe paths [m/s]")
    policy.set_defaults(func=cmd_policy)
