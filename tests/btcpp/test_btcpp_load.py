"""The way back: the py_trees tree of an exported (or edited) BT.CPP XML."""

from __future__ import annotations

import pytest

from cip_bt.behaviours import TaskBoard, unique_namespace
from cip_bt.btcpp import from_xml, to_xml
from cip_bt.btcpp.compare import box_robot, run_py_trees
from cip_bt.compiler import compile_tree
from cip_bt.errors import XmlError
from cip_bt.testing import tick_until_done


def shape(root) -> list[tuple[str, str]]:
    return [(type(node).__name__, node.name) for node in root.iterate()]


def test_round_trip_builds_the_compiled_tree(box_graph):
    robot = box_robot(box_graph, "wide-light")
    compiled = compile_tree(box_graph, robot, namespace=unique_namespace())
    loaded = from_xml(to_xml(box_graph), box_graph, robot)
    assert shape(loaded) == shape(compiled)
    assert ("DecisionSelector", "ds1") in shape(loaded)


def run_text(graph, condition: str, text: str):
    robot = box_robot(graph, condition)
    board = TaskBoard(unique_namespace())
    result = tick_until_done(from_xml(text, graph, robot, board=board), step=robot.step)
    return result, board, robot


EDITED = """<root BTCPP_format="4" main_tree_to_execute="cell">
  <BehaviorTree ID="cell">
    <ReactiveSequence name="cell">
      <AlwaysSuccess name="part present"/>
      <Sequence name="sort">
        <SubTree ID="box-sorting" name="task"/>
        <AlwaysSuccess name="report"/>
      </Sequence>
    </ReactiveSequence>
  </BehaviorTree>
  {task}
</root>"""


def edited(graph) -> str:
    """The task, its branches swapped, inside a host tree of standard nodes."""
    text = to_xml(graph)
    task = text[text.index("<BehaviorTree") : text.index("<TreeNodesModel>")]
    s1b = task[task.index('<Sequence name="s1B">') : task.index('<Sequence name="s2">')]
    s2 = task[task.index('<Sequence name="s2">') : task.index("<CipNoBranch")]
    task = task.replace(s1b + s2, s2 + s1b).replace(
        'case_1="s1B" case_2="s2"', 'case_1="s2" case_2="s1B"'
    )
    return EDITED.format(task=task)


@pytest.mark.parametrize(("condition", "branch"), [("wide-light", "s1B"), ("small-heavy", "s2")])
def test_an_edited_xml_runs_with_the_same_decisions(box_graph, condition, branch):
    result, board, robot = run_text(box_graph, condition, edited(box_graph))
    robot_of_reference = box_robot(box_graph, condition)
    reference = run_py_trees(box_graph, robot_of_reference, step=robot_of_reference.step)
    assert reference.path == (branch,) and result.ticks == reference.ticks
    assert result.status.name == "SUCCESS"
    assert [d.chosen for d in board.trace] == [branch]
    # the swapped branches change the order of the distances, not the choice
    assert list(board.trace[0].distances) == ["s2", "s1B"]
    assert robot.holds == []


def test_the_edited_xml_runs_alike_in_btcpp(box_graph):
    bt = pytest.importorskip("behaviortreepy")
    from cip_bt.btcpp import register

    text = edited(box_graph)
    result, board, _ = run_text(box_graph, "small-light", text)
    robot = box_robot(box_graph, "small-light")
    factory = bt.BehaviorTreeFactory()
    nodes = register(factory, box_graph, robot)
    tree = factory.create_tree_from_text(text)
    status, ticks = bt.NodeStatus.RUNNING, 0
    while status == bt.NodeStatus.RUNNING:
        status = tree.tick_once()
        ticks += 1
        robot.step()
    assert (status.name, ticks) == (result.status.name, result.ticks)
    assert [d.to_dict() for d in nodes.trace] == [d.to_dict() for d in board.trace]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('<AlwaysSuccess name="end after s2" />', "<Parallel />"), r"node type 'Parallel'"),
        (('modality="gripper"', 'modality="pose"'), "decides on 'gripper'"),
        (("CipTrack.s2 ", "CipTrack.s9 "), r"action 's9' is not in the task graph"),
        (('case_2="s2"', 'case_2="s3"'), r"switches on \['s1B', 's3'\]"),
        (('ID="CipDecide.ds1"', 'ID="CipDecide.s1A"'), "not a decision state"),
        (('variable="{ds1_chosen}"', 'variable="{other}"'), "switches on '{other}'"),
        (('BTCPP_format="4"', 'BTCPP_format="3"'), 'expected <root BTCPP_format="4">'),
        (('main_tree_to_execute="box-sorting"', 'main_tree_to_execute="x"'), "'x' is not"),
        (('<AlwaysSuccess name="end after s2" />', "<Oops"), "XML: "),
    ],
)
def test_an_xml_that_cannot_be_loaded_says_where(box_graph, edit, message):
    robot = box_robot(box_graph, "wide-light")
    text = to_xml(box_graph)
    assert edit[0] in text
    with pytest.raises(XmlError, match=message):
        from_xml(text.replace(*edit), box_graph, robot)


def test_error_messages_name_the_element(box_graph):
    text = to_xml(box_graph).replace('<AlwaysSuccess name="end after s2" />', "<Wait/>")
    with pytest.raises(ValueError) as caught:
        from_xml(text, box_graph, box_robot(box_graph, "wide-light"))
    assert str(caught.value).startswith(
        "/BehaviorTree[box-sorting]/Sequence[s1A]/Sequence[ds1]/Sequence[s2]/Wait[Wait]"
    )


def test_subtrees_with_ports_or_cycles_are_refused(box_graph):
    robot = box_robot(box_graph, "wide-light")
    cyclic = EDITED.format(task="").replace(
        '<SubTree ID="box-sorting" name="task"/>', '<SubTree ID="cell"/>'
    )
    with pytest.raises(ValueError, match="includes itself"):
        from_xml(cyclic, box_graph, robot)
    with_ports = edited(box_graph).replace('name="task"', 'name="task" speed="2"')
    with pytest.raises(ValueError, match=r"ports of subtree 'box-sorting'.*\['speed'\]"):
        from_xml(with_ports, box_graph, robot)


def test_wrong_types_are_refused(box_graph):
    robot = box_robot(box_graph, "wide-light")
    with pytest.raises(TypeError, match="XML text"):
        from_xml(b"<root/>", box_graph, robot)
    with pytest.raises(TypeError, match="TaskGraph"):
        from_xml(to_xml(box_graph), None, robot)
