"""Reading an HDF5 file without trusting it: links, storage, types and sizes checked.

An HDF5 file can make its reader read other files: a dataset's raw data may lie in
files named by the dataset (external storage: any path, the system's password file
included), a virtual dataset maps datasets of other files into its own (and reads as
zeros where a source file is missing), and an external link puts another file's object
in place of one of its own. :class:`FileAccess` refuses all three unless the caller
allows them (``allow_external``). Allowed, each is followed only to files inside one
folder, the file's own unless another is given (``external_root``): names are resolved
here, symbolic links included, and never left to HDF5's search paths (external links
are followed here; external storage and virtual sources are read with HDF5's prefix
set to the folder that was checked).

Every object is reached link by link (soft links followed within their file, at most
:attr:`~cip_bt.dataset.limits.DatasetLimits.max_link_hops`), must be of the kind the
reader expects (a group where a group belongs, a numeric dataset where data
belongs), and every dataset's and attribute's size is checked against the limits
before it is read. Whatever is wrong ends in :class:`~cip_bt.errors.DatasetError`
naming the file and the key.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cip_bt.dataset.limits import DatasetLimits, check_count
from cip_bt.errors import DatasetError

PREFIX_VARIABLES = ("HDF5_EXTFILE_PREFIX", "HDF5_VDS_PREFIX")
"""Environment variables by which HDF5 would look elsewhere than the checked folder."""

_NUMERIC = "fiu"


@dataclass(frozen=True)
class Reached:
    """An object of a file, and how it was reached: through ``parent`` under ``name``,
    in ``file`` (an external link leads into another file)."""

    obj: Any
    parent: Any
    name: str
    file: Path


class FileAccess:
    """One demonstration file, opened for reading; use as a context manager.

    Args:
        h5py: the h5py module.
        path: the file.
        limits: what the file may make the reader do.
        allow_external: follow external links, external storage and virtual datasets
            (only into ``external_root``).
        external_root: the folder they may lead into; the file's own by default.
    """

    def __init__(
        self,
        h5py: Any,
        path: Path,
        *,
        limits: DatasetLimits,
        allow_external: bool = False,
        external_root: Path | None = None,
    ) -> None:
        self.h5py = h5py
        self.path = path
        self.limits = limits
        self.allow_external = bool(allow_external)
        self.root = Path(external_root if external_root is not None else path.parent).resolve()
        self.elements = 0
        self._files: dict[Path, Any] = {}
        self._own = path.resolve()
        self.handle = self._open(self._own)

    def __enter__(self) -> FileAccess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the file and every file opened through it."""
        for handle in self._files.values():
            handle.close()
        self._files.clear()

    # -- reaching objects -------------------------------------------------------------

    def node(self, where: str) -> Reached | None:
        """The object at ``where`` (a path from the file's root), None if there is none."""
        return self._walk(self.handle, self._own, where.strip("/").split("/"), where, hops=0)

    def group(self, where: str, *, missing_ok: bool = False) -> Any:
        """The group at ``where``; refused if it is missing (unless ``missing_ok``) or data."""
        node = self.node(where)
        if node is None:
            if missing_ok:
                return None
            raise DatasetError(f"{self.path}: no group {where!r}")
        if not isinstance(node.obj, self.h5py.Group):
            raise DatasetError(f"{self.path}: {where} is a dataset; a group belongs there")
        return node.obj

    def members(self, where: str, *, limit: int | None = None, name: str = "max_members") -> list:
        """The names in the group at ``where``, counted against the limit first."""
        group = self.group(where)
        check_count(len(group), limit or self.limits.max_members, name=name, where=self._at(where))
        return list(group)

    def has(self, where: str) -> bool:
        """Whether an object is at ``where`` (a broken link is refused, not absent)."""
        return self.node(where) is not None

    def _walk(self, group: Any, file: Path, parts: list[str], where: str, *, hops: int):
        node = Reached(group, None, "", file)
        for part in (p for p in parts if p):
            if not isinstance(node.obj, self.h5py.Group):
                raise DatasetError(f"{self.path}: {where}: a dataset where a group belongs")
            link = node.obj.get(part, getlink=True)
            if link is None:
                return None
            if isinstance(link, self.h5py.HardLink):
                node = Reached(self._hard(node.obj, part, node.file), node.obj, part, node.file)
                continue
            hops += 1
            check_count(
                hops, self.limits.max_link_hops, name="max_link_hops", where=self._at(where)
            )
            node = self._follow(link, node, where, hops)
        return node

    def _hard(self, group: Any, name: str, file: Path) -> Any:
        """The member ``name``; a dataset is opened with HDF5's prefixes for external
        storage and virtual sources set to its file's folder, where they are checked."""
        if group.get(name, getclass=True) is not self.h5py.Dataset:
            return group[name]
        access = self.h5py.h5p.create(self.h5py.h5p.DATASET_ACCESS)
        folder = os.fsencode(str(file.parent) + os.sep)
        access.set_efile_prefix(folder)
        access.set_virtual_prefix(folder)
        return self.h5py.Dataset(self.h5py.h5d.open(group.id, name.encode(), dapl=access))

    def _follow(self, link: Any, node: Reached, where: str, hops: int) -> Reached:
        if isinstance(link, self.h5py.SoftLink):
            start = self._files[node.file] if link.path.startswith("/") else node.obj
            found = self._walk(start, node.file, link.path.split("/"), where, hops=hops)
            if found is None:
                raise DatasetError(
                    f"{self._at(where)}: a soft link to {link.path!r}, which is missing"
                )
            return found
        if isinstance(link, self.h5py.ExternalLink):
            target = self._outside(where, f"an external link to {link.filename}:{link.path}",
                                   node.file, link.filename)
            found = self._walk(self._open(target), target, link.path.split("/"), where, hops=hops)
            if found is None:
                raise DatasetError(
                    f"{self._at(where)}: a broken external link: {link.path!r} is not in {target}"
                )
            return found
        raise DatasetError(f"{self._at(where)}: a link of a kind cip_bt does not follow ({link!r})")

    def _open(self, path: Path) -> Any:
        if path not in self._files:
            check_count(len(self._files) + 1, self.limits.max_files, name="max_files",
                        where=str(self.path))
            self._files[path] = self.h5py.File(path, "r")
        return self._files[path]

    # -- what may lie outside ---------------------------------------------------------

    def _outside(self, where: str, what: str, file: Path, name: str | bytes) -> Path:
        """The checked path of a file ``what`` names, relative to ``file``'s folder."""
        if not self.allow_external:
            raise DatasetError(
                f"{self._at(where)}: {what}. Data outside the file is not read unless "
                "allowed: read_dataset(..., allow_external=True) or cip-bt dataset import "
                "--allow-external (then only files in the file's own folder, or in the "
                "folder given by external_root= / --external-root)"
            )
        for variable in PREFIX_VARIABLES:
            if os.environ.get(variable):
                raise DatasetError(
                    f"{self._at(where)}: {what}, and {variable} is set: HDF5 would look "
                    f"there rather than in the checked folder; unset it to read this file"
                )
        text = os.fsdecode(name)
        target = (file.parent / text).resolve()
        if not target.is_relative_to(self.root):
            raise DatasetError(
                f"{self._at(where)}: {what}, outside {self.root}; give the folder it lies in "
                "(external_root=, --external-root) if you trust it"
            )
        if not target.is_file():
            raise DatasetError(f"{self._at(where)}: {what}, and {target} does not exist")
        return target

    def _at(self, where: str) -> str:
        return f"{self.path}: {where}"

    # -- data -------------------------------------------------------------------------

    def shape(self, where: str) -> tuple[int, ...]:
        """The shape of the numeric dataset at ``where``, nothing read."""
        return tuple(self._dataset(where).obj.shape)

    def read(self, where: str) -> np.ndarray:
        """The numeric dataset at ``where``, its size counted against the limits first."""
        node = self._dataset(where)
        dataset = node.obj
        size = int(np.prod(dataset.shape, dtype=np.float64))
        check_count(self.elements + size, self.limits.max_elements, name="max_elements",
                    where=self._at(where))
        self.elements += size
        dataset = self._storage(node, where)
        try:
            return np.asarray(dataset[()])
        except OSError as exc:
            raise DatasetError(f"{self._at(where)}: cannot be read ({exc})") from None

    def _dataset(self, where: str) -> Reached:
        node = self.node(where)
        if node is None:
            raise DatasetError(f"{self._at(where)}: missing")
        if not isinstance(node.obj, self.h5py.Dataset):
            raise DatasetError(f"{self._at(where)}: a group where a dataset belongs")
        dtype = node.obj.dtype
        if dtype.kind not in _NUMERIC or dtype.fields is not None or dtype.subdtype is not None:
            raise DatasetError(f"{self._at(where)}: holds {dtype}, not numbers")
        return node

    def _storage(self, node: Reached, where: str) -> Any:
        """The dataset, once whatever it reads outside itself is checked."""
        dataset = node.obj
        for name, _offset, _size in dataset.external or ():
            self._outside(where, f"a dataset whose data lies in {os.fsdecode(name)}",
                          node.file, name)
        if dataset.is_virtual:
            self._check_virtual(node, where)
        return dataset

    def _check_virtual(self, node: Reached, where: str) -> None:
        for source in node.obj.virtual_sources():
            what = f"a virtual dataset reading {source.file_name}:{source.dset_name}"
            if "%" in source.file_name or "%" in source.dset_name:
                raise DatasetError(f"{self._at(where)}: {what}, a pattern of names; not followed")
            if source.file_name == ".":
                file = self._outside(where, what, node.file, node.file.name)
            else:
                file = self._outside(where, what, node.file, source.file_name)
            self._plain_source(self._open(file), source.dset_name, where, what)

    def _plain_source(self, handle: Any, name: str, where: str, what: str) -> None:
        obj = handle
        for part in (p for p in name.split("/") if p):
            link = obj.get(part, getlink=True) if isinstance(obj, self.h5py.Group) else None
            if not isinstance(link, self.h5py.HardLink):
                raise DatasetError(f"{self._at(where)}: {what}, which is missing or a link")
            obj = obj[part]
        if not isinstance(obj, self.h5py.Dataset) or obj.is_virtual or obj.external:
            raise DatasetError(
                f"{self._at(where)}: {what}, which is not a dataset stored in its own file"
            )

    # -- attributes -------------------------------------------------------------------

    def attribute(self, where: str, key: str) -> Any:
        """Attribute ``key`` of the object at ``where`` (None if absent), size checked."""
        node = self.node(where) if where else Reached(self.handle, None, "", self._own)
        if node is None or key not in node.obj.attrs:
            return None
        here = f"{self._at(where or '/')}.attrs[{key!r}]"
        try:
            size = node.obj.attrs.get_id(key).get_storage_size()
        except RuntimeError:  # an empty attribute: HDF5 reports its size 0 as an error
            size = 0
        check_count(size, self.limits.max_attribute_bytes, name="max_attribute_bytes", where=here)
        try:
            value = node.obj.attrs[key]
        except (OSError, TypeError, ValueError) as exc:
            raise DatasetError(f"{here}: cannot be read ({exc})") from None
        if isinstance(value, (bytes, str)):
            check_count(len(value), self.limits.max_attribute_bytes,
                        name="max_attribute_bytes", where=here)
        return value
