"""The fitted plant as a plain plant file (``--model``): overrides with each value's interval and record as comments."""

from ecuboost.errors import ModelParameterError
from ecuboost.fit import parameters
from ecuboost.fit.summary import parameter_rows
from ecuboost.tomlfile import read_toml, write_toml


def start_overrides(path):
    """'section.key' -> value of the model file at ``path`` (None: none)."""
    if path is None:
        return {}
    doc = read_toml(path, ModelParameterError, "model file")
    return {f"{section}.{key}": value for section, table in doc.items() if isinstance(table, dict)
            for key, value in table.items()}


def model_document(result, start_path=None):
    """({section: {key: value}}, {'section.key': comment}) of the fitted plant."""
    flat = start_overrides(start_path)
    flat.update(parameters.overrides(result.base, result.estimate.z))
    comments = {}
    for row in parameter_rows(result):
        if not row["identified"]:
            continue
        lo, hi = row["interval95"]
        unit = row["unit"] or "x nominal"
        if not row["unit"]:
            lo, hi = lo / row["nominal"], hi / row["nominal"]
        for key in row["keys"]:
            comments[key] = (f"fitted {row['meaning']}: 95 % interval {lo:.4g} .. {hi:.4g} {unit} "
                             f"(nominal {row['nominal']:.4g})")
    doc = {}
    for name, value in sorted(flat.items()):
        section, key = name.split(".", 1)
        doc.setdefault(section, {})[key] = value
    return doc, comments


def write_model(result, path, sources, start_path=None):
    """Write the fitted plant to ``path`` (TOML, atomically) with a header naming the records."""
    doc, comments = model_document(result, start_path)
    header = [f"ecuboost plant model fitted by `ecuboost fit` (method: docs/fit.md) to {', '.join(sources)}",
              f"validation: {result.scheme.describe()}; start model: {start_path or 'the shipped plant.toml'}"]
    header += [line for line in result.verdicts]
    for row in parameter_rows(result):
        if not row["identified"]:
            header.append(f"{row['name']}: not identified by this record, kept at {row['nominal']:.4g} "
                          f"{row['unit']}".rstrip())
    write_toml(path, doc, comments, header)
