"""How much a demonstration file may make :func:`~cip_bt.dataset.read_dataset` do.

A file of a few kilobytes can declare a dataset of billions of samples (HDF5 compresses
zeros to nothing), a JSON attribute nested a hundred thousand deep, or trials whose
DTW would need terabytes. Every size, count and depth a file declares is checked
against :class:`DatasetLimits` before anything of that size is allocated; beyond a
limit the file is refused with :class:`~cip_bt.errors.DatasetError`, naming the file,
the key and the limit.

The defaults (:data:`DEFAULT_LIMITS`) hold the largest recordings cip_bt's own
sessions make many times over. To read a larger file, raise the limit that refused
it: ``read_dataset(path, limits=DatasetLimits(max_total_samples=10_000_000))`` or
``dataclasses.replace(DEFAULT_LIMITS, ...)``; on the command line
``cip-bt dataset import FILE --limit max_total_samples=10000000``.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from cip_bt.errors import DatasetError


@dataclass(frozen=True)
class DatasetLimits:
    """The limits one read of a demonstration file is checked against.

    Attributes:
        max_demos: ``demo_<k>`` groups in ``data``.
        max_samples: samples of one demo (10,000 s at 50 Hz), also after resampling.
        max_total_samples: samples of all demos together.
        max_elements: numbers read from the whole file (every dataset read, the
            models' arrays included): 8 bytes each.
        max_members: members of any one group the reader lists.
        max_attribute_bytes: bytes of one attribute (the graph and edits JSON).
        max_json_depth: nesting of ``[`` and ``{`` in a JSON attribute.
        max_link_hops: soft or external links followed to reach one object.
        max_files: files opened through external links and virtual datasets.
        max_fit_cells: DTW cells (samples of a trial times samples of the first
            trial) of one alignment when an action is encoded again.
    """

    max_demos: int = 10_000
    max_samples: int = 500_000
    max_total_samples: int = 2_000_000
    max_elements: int = 100_000_000
    max_members: int = 20_000
    max_attribute_bytes: int = 16 * 1024 * 1024
    max_json_depth: int = 64
    max_link_hops: int = 16
    max_files: int = 8
    max_fit_cells: int = 16_000_000

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"DatasetLimits.{field.name}: expected an int >= 1, got {value!r}")

    def raised(self, settings: Mapping[str, str | int]) -> DatasetLimits:
        """These limits with some replaced, e.g. ``{"max_total_samples": "10000000"}``.

        Raises:
            ValueError: an unknown limit or a value that is not an integer.
        """
        names = {f.name for f in dataclasses.fields(self)}
        changes = {}
        for name, value in settings.items():
            if name not in names:
                raise ValueError(f"limit {name!r} is not one of {', '.join(sorted(names))}")
            try:
                changes[name] = int(value)
            except ValueError:
                raise ValueError(f"limit {name}: expected an integer, got {value!r}") from None
        return dataclasses.replace(self, **changes)


DEFAULT_LIMITS = DatasetLimits()
"""The limits :func:`~cip_bt.dataset.read_dataset` uses unless given others."""

_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')


def json_depth(text: bytes) -> int:
    """The deepest nesting of ``[`` and ``{`` in JSON text, strings left out.

    Counted without recursion, so a hostile depth is measured, not followed.
    """
    bare = np.frombuffer(_STRING.sub(b'""', text), dtype=np.uint8)
    steps = np.zeros(len(bare), dtype=np.int64)
    steps[(bare == ord("[")) | (bare == ord("{"))] = 1
    steps[(bare == ord("]")) | (bare == ord("}"))] = -1
    return int(np.cumsum(steps).max(initial=0))


def check_count(value: int, limit: int, *, name: str, where: str) -> None:
    """Refuse ``value`` over ``limit``: DatasetError naming where and the limit."""
    if value > limit:
        raise DatasetError(
            f"{where}: {value:,} {name.replace('max_', '').replace('_', ' ')}, over the "
            f"limit {name}={limit:,} (DatasetLimits; raise it with "
            f"limits=DatasetLimits({name}=...) or --limit {name}=N if the file is trusted)"
        )
