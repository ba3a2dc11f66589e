"""The errors of the web app that carry the HTTP status of their answer."""

from __future__ import annotations

from cip_bt.errors import CipBtError


class RequestError(CipBtError, ValueError):
    """A request that cannot be taken; nothing was changed.

    Attributes:
        status: the HTTP status that says why (400 malformed, 404 unknown, 409 not now,
            422 outside what is allowed).
    """

    def __init__(self, message: str, *, status: int) -> None:
        super().__init__(message)
        self.status = int(status)
