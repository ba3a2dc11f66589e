"""What SBP's switches entered, told from the solutions, and its one dict form."""

from __future__ import annotations

import pytest

from cip_bt.learning import ActionModel
from cip_bt.learning.synthetic import demonstration_and_repetition, grasp_and_lift, reach
from cip_bt.state import GRASP_STATUS, held_steps
from cip_bt.teaching.sbp import Switch, Transition
from cip_bt.teaching.sbp.switches import phase_of, turn_done_at, turn_while_holding


@pytest.fixture(scope="module")
def lift():
    return ActionModel.fit(list(demonstration_and_repetition(grasp_and_lift)))


def test_phases_follow_the_grasp_status():
    trials = [t.copy() for t in demonstration_and_repetition(grasp_and_lift)]
    for trial in trials:
        trial[-40:, GRASP_STATUS] = -1.0  # the object let go for the last 40 steps
    model = ActionModel.fit(trials)
    held = held_steps(model.mean)
    assert phase_of(model, 0) == phase_of(model, int(held[0]) - 1) == "before grasp"
    assert phase_of(model, int(held[0])) == phase_of(model, int(held[-1])) == "holding"
    assert phase_of(model, int(held[-1]) + 1) == phase_of(model, model.n_steps - 1)
    assert phase_of(model, model.n_steps - 1) == "after release"


def test_turns_count_from_the_grasp(lift):
    # the reach turns 30 degrees about z before the grasp; the lift does not turn
    assert turn_done_at(lift, 0) == pytest.approx(30.0, abs=2.0)
    assert turn_done_at(lift, int(held_steps(lift.mean)[-1])) < 2.0
    assert turn_while_holding(lift) < 2.0
    never_holds = ActionModel.fit(list(demonstration_and_repetition(reach)))
    assert turn_while_holding(never_holds) == 0.0


def _transition(model, to_step, measured):
    return Transition(
        from_solution=0,
        from_step=100,
        modality="gripper",
        to_solution=1,
        to_step=to_step,
        distance=3.5,
        measured=tuple(float(v) for v in measured),
    )


def test_a_switch_into_a_holding_state_tells_where_it_entered(lift):
    entry = int(held_steps(lift.mean)[len(held_steps(lift.mean)) // 2])
    measured = lift.mean[entry].copy()
    measured[2] += 0.03  # 3 cm above the entry state
    switch = Switch.of(_transition(lift, entry, measured), [lift, lift])
    assert switch.entry_phase == "holding"
    assert switch.entry_distance_m == pytest.approx(0.03, abs=1e-9)
    assert switch.nearest_holding_m <= switch.entry_distance_m  # the entry itself holds
    assert switch.entry_mahalanobis > 0.0 and switch.nearest_holding_mahalanobis > 0.0


def test_a_switch_into_a_solution_that_never_holds_has_no_nearest_holding_state():
    model = ActionModel.fit(list(demonstration_and_repetition(reach)))
    switch = Switch.of(_transition(model, 40, model.mean[40]), [model, model])
    assert switch.entry_phase == "before grasp"
    assert switch.nearest_holding_m is None and switch.nearest_holding_mahalanobis is None
    assert "nearest_holding_m" not in switch.to_dict()
    assert Switch.from_dict(switch.to_dict()) == switch


def test_the_dict_form_is_the_transitions_then_the_figures_and_reads_back(lift):
    entry = int(held_steps(lift.mean)[0]) + 5
    switch = Switch.of(_transition(lift, entry, lift.mean[entry]), [lift, lift])
    data = switch.to_dict()
    assert list(data) == [
        *switch.transition.to_dict(),
        "entry_phase",
        "turn_done_deg",
        "turn_total_deg",
        "entry_distance_m",
        "entry_mahalanobis",
        "nearest_holding_m",
        "nearest_holding_mahalanobis",
        "nearest_holding_distances",
    ]
    assert set(data["nearest_holding_distances"]) == {
        "pose",
        "wrench",
        "gripper",
    }
    assert Switch.from_dict(data) == switch
    del data["entry_phase"]
    with pytest.raises(ValueError, match=r"needs the fields \['entry_phase'\]"):
        Switch.from_dict(data)
