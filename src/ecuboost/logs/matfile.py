"""MATLAB ``.mat`` logs: v5 via scipy.io, v7.3 (HDF5) via h5py, sized before decoding.

Channels are numeric vectors by path (``run1.wg_pos``); a lone struct's fields also answer to bare
names. The file has no units: the map gives them. Details: docs/logs.md.
"""

import struct
import zlib

import numpy as np

from ecuboost.budget import check_memory
from ecuboost.errors import DataFormatError, EcuboostError
from ecuboost.logs.rawlog import Channel, RawLog, constant

V5_HEADER_BYTES = 128
MI_COMPRESSED = 15
TAG_BYTES = 8


def _vector(value):
    """``value`` as a float64 vector if it is a numeric vector, else None."""
    array = np.asarray(value)
    if array.dtype.kind not in "biuf" or array.ndim == 0:
        return None
    if array.ndim > 1 and sorted(array.shape)[-2] != 1:
        return None
    return array.ravel().astype(np.float64)


def _walk_v5(prefix, value, found, skipped):
    """Numeric vectors under a loadmat value as path -> array."""
    if isinstance(value, dict):
        for key, item in value.items():
            _walk_v5(f"{prefix}.{key}" if prefix else key, item, found, skipped)
        return
    vector = _vector(value) if isinstance(value, (np.ndarray, int, float)) else None
    if vector is None or vector.size < 2:
        skipped.append(prefix)
    else:
        found[prefix] = constant(vector)


def v5_stored_bytes(path, data) -> int:
    """Decompressed bytes of the v5 data elements, from their tags only."""
    order = "<" if bytes(data[126:128]) == b"IM" else ">"
    total, at = 0, V5_HEADER_BYTES
    while at + TAG_BYTES <= len(data):
        kind, size = struct.unpack_from(order + "II", data, at)
        body = at + TAG_BYTES
        if kind == MI_COMPRESSED:
            inner = zlib.decompressobj().decompress(bytes(data[body:body + min(size, 4096)]), TAG_BYTES)
            if len(inner) < TAG_BYTES:
                raise DataFormatError(f"{path}: byte offset {body}: a compressed element too short to hold its tag")
            size_inner = struct.unpack_from(order + "I", inner, 4)[0]
            total += size_inner
        else:
            total += size
        at = body + size + (-size % 8 if kind != MI_COMPRESSED else 0)
    return total


def _raw(path, version, found, skipped, structs, sizes=None):
    """RawLog of a .mat's vectors (path -> loader); a lone struct's fields aliased."""
    if not found:
        raise DataFormatError(f"{path}: no numeric vector in this MAT-file (left out: {', '.join(skipped) or 'none'})")
    raw = RawLog(str(path), "mat", f"MATLAB {version} MAT-file", {}, row_name=lambda i: f"sample {i + 1}")
    for name, load in found.items():
        raw.add(Channel(name, "", load, size=(sizes or {}).get(name)))
    tops = {name.split(".")[0] for name in found}
    if len(tops) == 1 and tops <= structs:
        top = tops.pop()
        raw.aliases = {name[len(top) + 1:]: name for name in found}
    if skipped:
        raw.notes.append(f"{path}: not numeric vectors, left out: {', '.join(skipped)}")
    return raw


def read_mat5(path, data=None):
    """RawLog of a v5 MAT-file via scipy.io; refused beyond the memory budget first."""
    from scipy.io import loadmat

    try:
        if data is not None:
            check_memory(v5_stored_bytes(path, data), "decoding its variables", path)
        content = loadmat(str(path), simplify_cells=True)
    except EcuboostError:
        raise
    except Exception as exc:  # noqa: BLE001 - scipy raises many types (zlib.error, IndexError, MatReadError) for damage
        raise DataFormatError(f"{path}: not a readable MATLAB v5 MAT-file: {type(exc).__name__}: {exc}") from None
    variables = {k: v for k, v in content.items() if not k.startswith("__")}
    found, skipped = {}, []
    _walk_v5("", variables, found, skipped)
    return _raw(path, "v5", found, skipped, {k for k, v in variables.items() if isinstance(v, dict)})


def _dataset_loader(path, name, key):
    """Loader of HDF5 dataset ``key`` of ``path`` as channel ``name``, read on use."""
    def load():
        import h5py

        try:
            with h5py.File(str(path), "r") as handle:
                return _vector(handle[key][()])
        except Exception as exc:  # noqa: BLE001 - h5py raises many types for damaged chunks and heaps
            raise DataFormatError(f"{path}: channel {name!r}: unreadable data: {type(exc).__name__}: {exc}") from None
    return load


def _walk_v73(path, prefix, node, listing):
    """List numeric vectors under an h5py group from their shapes, reading nothing.

    ``listing``: (name -> loader, name -> samples, skipped names).
    """
    import h5py

    found, sizes, skipped = listing
    for key in node.keys():
        if not prefix and key.startswith("#"):
            continue  # MATLAB's own references (#refs#, #subsystem#)
        name = f"{prefix}.{key}" if prefix else key
        try:
            item = node[key]
            if isinstance(item, h5py.Group):
                _walk_v73(path, name, item, listing)
                continue
            kind = item.attrs.get("MATLAB_class", b"")
            shape, dtype = item.shape, item.dtype
        except Exception:  # noqa: BLE001 - a dangling link or a damaged header: this one is left out
            skipped.append(f"{name} (unreadable)")
            continue
        kind = kind.decode() if isinstance(kind, bytes) else str(kind)
        vector = (kind not in ("char", "cell") and dtype.kind in "biuf" and 1 <= len(shape) <= 2
                  and (len(shape) == 1 or min(shape) == 1) and int(np.prod(shape)) >= 2)
        if not vector:
            skipped.append(name)
            continue
        found[name] = _dataset_loader(path, name, item.name)
        sizes[name] = int(np.prod(shape))


def read_mat73(path, data=None):
    """RawLog of a v7.3 (HDF5) MAT-file via h5py; vectors read when used."""
    import h5py

    found, sizes, skipped = {}, {}, []
    try:
        with h5py.File(str(path), "r") as handle:
            _walk_v73(path, "", handle, (found, sizes, skipped))
            structs = {name.split(".")[0] for name in found if "." in name}
            structs = {k for k in structs if isinstance(handle.get(k), h5py.Group)}
    except EcuboostError:
        raise
    except Exception as exc:  # noqa: BLE001 - h5py raises OSError, RuntimeError, KeyError ... for damaged files
        raise DataFormatError(f"{path}: not a readable MATLAB v7.3 (HDF5) MAT-file: {type(exc).__name__}: {exc}") \
            from None
    return _raw(path, "v7.3", found, skipped, structs, sizes)
