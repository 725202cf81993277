"""MATLAB ``.mat`` files: v5 through scipy.io, v7.3 (HDF5) through h5py.

Every numeric vector becomes a channel named by its path: a top-level variable ``p_ic``, a
struct field ``run1.wg_pos`` (dotted, nested structs too). In a file whose only variable is one
struct, the fields also answer to their names without the struct's (``wg_pos``), so one channel
map serves several such files. Integer and logical vectors become floats; matrices, text, cells
and scalars are left out with a note. The file gives no units: the channel map does.
"""

import numpy as np

from ecuboost.errors import DataFormatError
from ecuboost.logs.rawlog import Channel, RawLog, constant



def _vector(value):
    """Return ``value`` as a float64 vector if it is a numeric vector (any orientation), else None."""
    array = np.asarray(value)
    if array.dtype.kind not in "biuf" or array.ndim == 0:
        return None
    if array.ndim > 1 and sorted(array.shape)[-2] != 1:
        return None
    return array.ravel().astype(np.float64)


def _walk_v5(prefix, value, found, skipped):
    """Collect the numeric vectors under a loadmat value (dicts are structs) as path -> array."""
    if isinstance(value, dict):
        for key, item in value.items():
            _walk_v5(f"{prefix}.{key}" if prefix else key, item, found, skipped)
        return
    vector = _vector(value) if isinstance(value, (np.ndarray, int, float)) else None
    if vector is None or vector.size < 2:
        skipped.append(prefix)
    else:
        found[prefix] = vector


def _walk_v73(prefix, node, found, skipped):
    """Collect the numeric vectors under an h5py group (MATLAB structs are groups) as path -> array."""
    import h5py

    for key, item in node.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(item, h5py.Group):
            _walk_v73(path, item, found, skipped)
            continue
        kind = item.attrs.get("MATLAB_class", b"")
        kind = kind.decode() if isinstance(kind, bytes) else str(kind)
        vector = None if kind in ("char", "cell") or item.dtype.kind not in "biuf" else _vector(item[()])
        if vector is None or vector.size < 2:
            skipped.append(path)
        else:
            found[path] = vector


def _raw(path, version, found, skipped, structs):
    """Build the RawLog of a .mat file from its vectors; alias the fields of a lone struct."""
    if not found:
        raise DataFormatError(f"{path}: no numeric vector in this MAT-file (left out: {', '.join(skipped) or 'none'})")
    raw = RawLog(str(path), "mat", f"MATLAB {version} MAT-file", {}, row_name=lambda i: f"sample {i + 1}")
    for name, vector in found.items():
        raw.add(Channel(name, "", constant(vector)))
    tops = {name.split(".")[0] for name in found}
    if len(tops) == 1 and tops <= structs:
        top = tops.pop()
        raw.aliases = {name[len(top) + 1:]: name for name in found}
    if skipped:
        raw.notes.append(f"{path}: not numeric vectors, left out: {', '.join(skipped)}")
    return raw


def read_mat5(path, data=None):
    """Read a MATLAB v5 MAT-file through scipy.io into a RawLog."""
    from scipy.io import loadmat

    try:
        content = loadmat(str(path), simplify_cells=True)
    except (ValueError, TypeError, OSError, NotImplementedError) as exc:
        raise DataFormatError(f"{path}: not a readable MATLAB v5 MAT-file: {exc}") from None
    variables = {k: v for k, v in content.items() if not k.startswith("__")}
    found, skipped = {}, []
    _walk_v5("", variables, found, skipped)
    return _raw(path, "v5", found, skipped, {k for k, v in variables.items() if isinstance(v, dict)})


def read_mat73(path, data=None):
    """Read a MATLAB v7.3 (HDF5) MAT-file through h5py into a RawLog."""
    import h5py

    try:
        with h5py.File(str(path), "r") as handle:
            found, skipped = {}, []
            tops = {k: v for k, v in handle.items() if not k.startswith("#")}
            for key, item in tops.items():
                if isinstance(item, h5py.Group):
                    _walk_v73(key, item, found, skipped)
                else:
                    _walk_v73("", {key: item}, found, skipped)
            structs = {k for k, v in tops.items() if isinstance(v, h5py.Group)}
    except OSError as exc:
        raise DataFormatError(f"{path}: not a readable MATLAB v7.3 (HDF5) MAT-file: {exc}") from None
    return _raw(path, "v7.3", found, skipped, structs)
