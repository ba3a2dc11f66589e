"""A task taught with a camera: a vision anomaly, a decision on vision, its files, and
robots of the wrong layout refused by name."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from py_trees.common import Status

from cip_bt.errors import GraphError, GraphFileError, GraphFileWarning
from cip_bt.graph import TaskGraph
from cip_bt.learning import ActionModel, synthetic
from cip_bt.state import BASE_LAYOUT, VISION_LAYOUT
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot, tick_until_done

RED = (0.72, 0.14)
BLUE = (0.13, 0.21)


def coloured(colour, seed):
    demo, repetition = synthetic.demonstration_and_repetition(synthetic.grasp_and_lift, seed=seed)
    return [
        synthetic.with_colour(demo, colour, seed=seed),
        synthetic.with_colour(repetition, colour, seed=seed + 1),
    ]


def robot_seeing(model: ActionModel, colour) -> FakeRobot:
    robot = FakeRobot(initial=model.mean[0])
    robot.override("cr", colour[0]).override("cg", colour[1])
    return robot


@pytest.fixture(scope="module")
def taught():
    """s1 for the red box; the blue box's vision anomaly; s2 for it from t_alpha on."""
    first = ActionModel.fit(coloured(RED, 0))
    robot = robot_seeing(first, BLUE)
    with TaskTree(TaskGraph.from_action(first, task_name="colours"), robot) as task:
        result = tick_until_done(task, step=robot.step)
    anomaly = task.anomaly
    assert result.status == Status.FAILURE and anomaly is not None
    demo = synthetic.with_colour(synthetic.grasp_and_lift(seed=7), BLUE, seed=7)
    user = np.concatenate([anomaly.measurements[anomaly.t_alpha :], demo[anomaly.t_anomaly + 1 :]])
    repetition = synthetic.time_warp(user, n_steps=round(1.05 * len(user)), warp=0.1, seed=8)
    new = ActionModel.fit([user, repetition])
    return first, anomaly, new


@pytest.fixture()
def graph(taught):
    first, anomaly, new = taught
    graph = TaskGraph.from_action(first, task_name="colours")
    graph.extend("s1", anomaly, new)
    return graph


def test_the_other_colour_stops_the_robot_on_vision_alone(taught):
    _, anomaly, _ = taught
    assert anomaly.modality == "vision"
    assert (anomaly.t_thresh, anomaly.t_anomaly) == (0, 29)
    assert anomaly.measurements.shape == (30, 17)
    assert max(anomaly.ratios[m] for m in ("pose", "wrench", "gripper")) < 1.0


@pytest.mark.parametrize(("colour", "branch"), [(RED, "s1B"), (BLUE, "s2")])
def test_the_decision_state_decides_on_the_colour_it_sees(graph, colour, branch):
    decision = graph.decisions[0]
    assert decision.modality == "vision" and graph.layout == VISION_LAYOUT
    robot = robot_seeing(graph.action("s1A").model, colour)
    with TaskTree(graph, robot) as task:
        result = tick_until_done(task, step=robot.step)
        assert result.status == Status.SUCCESS and task.anomaly is None
        (record,) = task.trace
    assert record.chosen == branch and record.modality == "vision"
    assert record.measured == pytest.approx(colour)
    # commands are the 15 base dimensions, whatever the model holds
    assert {c.shape for c in robot.commands} == {(15,)}


def test_a_vision_graph_saves_its_layout_and_loads_equal(graph, tmp_path):
    graph.save(tmp_path)
    document = yaml.safe_load((tmp_path / "graph.yaml").read_text())
    assert document["schema_version"] == 5
    assert document["state"] == {
        "layout": "vision",
        "dimensions": list(VISION_LAYOUT.dimension_names),
        "modalities": {"pose": [0, 7], "wrench": [7, 13], "gripper": [13, 15], "vision": [15, 17]},
    }
    assert set(document["actions"][0]["thresholds"]) == {"pose", "wrench", "gripper", "vision"}
    loaded = TaskGraph.load(tmp_path)
    assert loaded.layout == VISION_LAYOUT and loaded.decisions[0].modality == "vision"
    for name, action in graph.actions.items():
        assert np.array_equal(loaded.action(name).model.mean, action.model.mean)


def _rewrite(folder, change):
    path = folder / "graph.yaml"
    document = yaml.safe_load(path.read_text())
    change(document)
    document.pop("sha256")  # a hand edit: checked as ever
    path.write_text(yaml.safe_dump(document, sort_keys=False))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["state"].update(layout="base"), r"state\.dimensions: .* not the base"),
        (lambda d: d["state"].update(layout="depth"), r"state\.layout: unknown state layout"),
        (lambda d: d["state"]["dimensions"].reverse(), r"state\.dimensions: .* vision layout"),
        (lambda d: d["state"]["modalities"].pop("vision"), r"state\.modalities"),
        (lambda d: d.update(schema_version=4), r"state: unknown key"),
        (lambda d: d.pop("state"), r"state: missing"),
    ],
)
def test_a_state_that_is_not_the_layout_it_names_is_refused(graph, tmp_path, change, message):
    graph.save(tmp_path)
    _rewrite(tmp_path, change)
    with pytest.raises(GraphFileError, match=message):
        TaskGraph.load(tmp_path)


def test_a_base_graph_named_vision_in_its_file_is_refused(tmp_path):
    demo, repetition = synthetic.demonstration_and_repetition(synthetic.grasp_and_lift)
    TaskGraph.from_action(ActionModel.fit([demo, repetition]), task_name="b").save(tmp_path)

    def claim_vision(document):
        document["state"] = {
            "layout": "vision",
            "dimensions": list(VISION_LAYOUT.dimension_names),
            "modalities": {"pose": [0, 7], "wrench": [7, 13], "gripper": [13, 15]}
            | {"vision": [15, 17]},
        }
        for action in document["actions"]:
            action["thresholds"]["vision"] = 3.72

    _rewrite(tmp_path, claim_vision)
    # the document reads (a hand edit, without its checksum); its arrays say otherwise
    with (
        pytest.warns(GraphFileWarning, match="no sha256 line"),
        pytest.raises(GraphFileError, match="arrays hold the base"),
    ):
        TaskGraph.load(tmp_path)


def test_a_robot_without_the_camera_is_refused_by_name(graph):
    base_robot = FakeRobot(initial=graph.action("s1A").model.mean[0, :15])
    with pytest.raises(ValueError, match=r"measures the base \(15-D.*needs the vision \(17-D"):
        TaskTree(graph, base_robot).tick_once()


def test_a_robot_with_a_camera_runs_a_graph_taught_without_one():
    demo, repetition = synthetic.demonstration_and_repetition(synthetic.grasp_and_lift)
    model = ActionModel.fit([demo, repetition])
    graph = TaskGraph.from_action(model, task_name="base")
    robot = FakeRobot(initial=np.r_[model.mean[0], BLUE])
    assert robot.layout == VISION_LAYOUT and graph.layout == BASE_LAYOUT
    with TaskTree(graph, robot) as task:
        assert tick_until_done(task, step=robot.step).status == Status.SUCCESS


def test_models_of_two_layouts_make_no_graph(graph):
    demo, repetition = synthetic.demonstration_and_repetition(synthetic.grasp_and_lift)
    base = ActionModel.fit([demo, repetition]).split(100)[1]
    with pytest.raises(GraphError, match=r"base \(15-D.* layout; .* vision \(17-D"):
        graph.add_action(graph.decisions[0].id, base)
    with pytest.raises(GraphError, match="modality must be one of"):
        TaskGraph.from_action(base, task_name="b").split("s1", 50, modality="vision")
