"""cip_bt.teaching exports the three methods alike, with what a user of each needs."""

from __future__ import annotations

import inspect

import cip_bt.teaching as teaching
from cip_bt.teaching import cip, sbp, uip

SESSIONS = {"CipSession": cip, "SbpSession": sbp.session, "UipSession": uip}
"""Each session and the module that is its home."""


def test_the_three_sessions_are_exported_from_their_homes():
    for name, home in SESSIONS.items():
        assert name in teaching.__all__
        assert getattr(teaching, name) is getattr(home, name)
        assert inspect.isclass(getattr(teaching, name))


def test_what_the_users_of_each_method_need_is_exported_once():
    needs = {
        sbp.pool: ["SolutionPool"],
        sbp.switches: ["Switch", "Transition"],
        uip: ["Press", "Sensed"],
    }
    for home, names in needs.items():
        for name in names:
            assert name in teaching.__all__
            assert getattr(teaching, name) is getattr(home, name)
            assert getattr(home, name).__module__ == home.__name__  # defined there, not copied


def test_every_export_is_documented():
    for name in teaching.__all__:
        assert inspect.getdoc(getattr(teaching, name)), name
    for name in SESSIONS:
        assert f":class:`{name}`" in teaching.__doc__
