"""Where sweep results go: memory, or a netCDF file rewritten atomically after every chunk.

The file is created whole at the start (every design `status` -1, 'not run yet'). After each
chunk it is copied to a temporary file in the same directory, the chunk's rows are written into
the copy (netCDF4, append mode), the copy is flushed to disk and `os.replace`d over the output.
A kill at any moment (kill -9 included) leaves the output as it was after the last finished
chunk: a chunk is in the file whole or not at all. Each chunk costs a copy of the file, so with
large time histories prefer large chunks. Memory holds one chunk, never the whole sweep.

Every chunk's rows carry a CRC-32 of the chunk's stored values (`checksum`, per design: its
chunk's), so a resume checks that what the file says is done still reads back as written
(`verify_chunks`) instead of trusting the status alone.
"""

import os
import shutil
import zlib
from pathlib import Path

import netCDF4
import numpy as np
import xarray as xr

from .._simulate.dataset import LABELS
from .schema import Field, Layout, PENDING


CHECKSUM = "checksum"


def chunk_checksum(layout: Layout, chunk: dict[str, np.ndarray]) -> int:
    """CRC-32 of a chunk's values in their stored types, variable by variable in layout order
    (text as UTF-8, each entry ended by a NUL)."""
    crc = 0
    for f in layout.fields:
        if f.name == CHECKSUM or f.name not in chunk:
            continue
        values = chunk[f.name]
        if f.dtype == "str":
            data = "\0".join(str(v) for v in np.asarray(values).ravel()).encode() + b"\0"
        else:
            data = np.ascontiguousarray(np.asarray(values, dtype=f.dtype)).tobytes()
        crc = zlib.crc32(data, zlib.crc32(f.name.encode(), crc))
    return crc


def _with_checksum(layout: Layout, chunk: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    n = len(next(iter(chunk.values())))
    return chunk | {CHECKSUM: np.full(n, chunk_checksum(layout, chunk), dtype=np.int64)}


def verify_chunks(path: Path, layout: Layout, size: int, done: np.ndarray) -> list[int]:
    """The first design of every chunk of `path` marked done whose stored values no longer
    give its checksum (damaged on disk); OSError if the file cannot be read, KeyError if it
    has no checksums (written by an earlier jaxhaul)."""
    bad = []
    names = [f.name for f in layout.fields if f.name != CHECKSUM]
    with netCDF4.Dataset(path, "r") as nc:
        nc.set_auto_mask(False)
        if CHECKSUM not in nc.variables:
            raise KeyError(CHECKSUM)
        stored = np.asarray(nc.variables[CHECKSUM][:])
        for start in range(0, len(done), size):
            if not done[start : start + size].all():
                continue
            chunk = {n: nc.variables[n][start : start + size] for n in names}
            if chunk_checksum(layout, chunk) != int(stored[start]):
                bad.append(start)
    return bad


def _coordinates_attr(layout: Layout) -> str:
    return " ".join([*layout.params, *layout.label_coordinates])


class MemoryStore:
    """Results held in numpy arrays; `dataset()` gives the xarray Dataset."""

    def __init__(self, layout: Layout):
        self.layout = layout
        self.arrays = {f.name: _filled(f, layout.shape(f)) for f in layout.fields}

    def done(self) -> np.ndarray:
        return self.arrays["status"] != PENDING

    def write(self, start: int, chunk: dict[str, np.ndarray]) -> None:
        for name, values in _with_checksum(self.layout, chunk).items():
            self.arrays[name][start : start + len(values)] = values

    def dataset(self) -> xr.Dataset:
        layout = self.layout
        data = {f.name: xr.Variable(f.dims, self.arrays[f.name], f.attrs) for f in layout.fields}
        coords = {"design": ("design", np.arange(layout.n_designs, dtype=np.int64),
                             LABELS["design"])}  # fmt: skip
        for name, values in layout.params.items():
            coords[name] = ("design", values, layout.param_attrs[name])
        for dim, (values, attrs) in layout.labels.items():
            coords[dim] = (dim, values, attrs)
        for name, (dim, values, attrs) in layout.label_coordinates.items():
            coords[name] = (dim, values, attrs)
        for name, (value, attrs) in layout.constants.items():
            data[name] = xr.Variable((), np.float64(value), attrs)
        return xr.Dataset(data, coords=coords, attrs=dict(layout.attrs))


def _filled(field: Field, shape: tuple[int, ...]) -> np.ndarray:
    dtype = object if field.dtype == "str" else field.dtype
    return np.full(shape, field.fill, dtype=dtype)


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.name}.partial")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _replace(tmp: Path, path: Path) -> None:
    _fsync(tmp)
    os.replace(tmp, path)
    _fsync(path.parent)  # the rename itself survives a crash


def _define(nc, layout: Layout) -> None:
    nc.createDimension("design", layout.n_designs)
    v = nc.createVariable("design", "i8", ("design",))
    v.setncatts(LABELS["design"])
    v[:] = np.arange(layout.n_designs, dtype=np.int64)
    for dim, (values, attrs) in layout.labels.items():
        nc.createDimension(dim, len(values))
        v = nc.createVariable(dim, str if values.dtype == object else values.dtype, (dim,))
        v.setncatts(attrs)
        v[:] = values
    for name, (dim, values, attrs) in layout.label_coordinates.items():
        v = nc.createVariable(name, str if values.dtype == object else values.dtype, (dim,))
        v.setncatts(attrs)
        v[:] = values
    for name, (value, attrs) in layout.constants.items():
        v = nc.createVariable(name, "f8", ())
        v.setncatts(attrs)
        v.assignValue(value)
    for name, values in layout.params.items():
        v = nc.createVariable(name, "f8", ("design",))
        v.setncatts(layout.param_attrs[name])
        v[:] = values
    for f in layout.fields:
        kind = str if f.dtype == "str" else f.dtype
        fill = f.fill if f.dtype == "float64" else None
        chunks = (1,) + layout.shape(f)[1:] if len(f.dims) > 1 else None
        v = nc.createVariable(f.name, kind, f.dims, fill_value=fill, chunksizes=chunks)
        v.setncatts(f.attrs | {"coordinates": _coordinates_attr(layout)})
        if f.dtype != "float64":
            v[:] = _filled(f, layout.shape(f))
    nc.setncatts(layout.attrs)


class FileStore:
    """Results in a netCDF file (engine netCDF4), updated atomically chunk by chunk."""

    def __init__(self, path: Path, layout: Layout, redo: np.ndarray | None = None):
        self.path = path
        self.layout = layout
        self.redo = redo  # designs to solve again although their status says done

    @classmethod
    def create(cls, path: Path, layout: Layout) -> "FileStore":
        """A new file with every design pending (replaces an existing one)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = _temporary(path)
        with netCDF4.Dataset(tmp, "w", format="NETCDF4") as nc:
            _define(nc, layout)
        _replace(tmp, path)
        return cls(path, layout)

    def done(self) -> np.ndarray:
        done = read_state(self.path)[1] != PENDING
        return done if self.redo is None else done & ~self.redo

    def write(self, start: int, chunk: dict[str, np.ndarray]) -> None:
        if self.redo is not None:
            self.redo[start : start + len(chunk["status"])] = False
        tmp = _temporary(self.path)
        shutil.copyfile(self.path, tmp)
        with netCDF4.Dataset(tmp, "a") as nc:
            for name, values in _with_checksum(self.layout, chunk).items():
                nc.variables[name][start : start + len(values)] = values
        _replace(tmp, self.path)

    def dataset(self) -> xr.Dataset:
        """The results, opened lazily from the file (use `.load()` to read them into memory)."""
        return xr.open_dataset(self.path, engine="netcdf4")


def read_state(path: Path) -> tuple[dict, np.ndarray]:
    """(global attributes, status per design) of an existing result file; OSError if unreadable."""
    with netCDF4.Dataset(path, "r") as nc:
        nc.set_auto_mask(False)
        attrs = {k: nc.getncattr(k) for k in nc.ncattrs()}
        if "status" not in nc.variables:
            return attrs, np.zeros(0, dtype=np.int32)
        return attrs, np.asarray(nc.variables["status"][:])
