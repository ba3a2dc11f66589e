"""What the web tests share: a hub with nothing in it (tests/web/web_client.py has the
HTTP client)."""

from __future__ import annotations

import pytest

pytest.importorskip("aiohttp")

from cip_bt.web.hub import Hub  # noqa: E402
from cip_bt.web.questions import QuestionBox  # noqa: E402
from cip_bt.web.teleop import TeleopChannel  # noqa: E402


@pytest.fixture
def hub() -> Hub:
    """A teaching session's hub with nothing taught yet, its box and channel empty."""
    return Hub(mode="teach", title="a test", questions=QuestionBox(), teleop=TeleopChannel())
