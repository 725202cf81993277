"""TOML input with errors naming the file, and the one TOML writer (tomli_w, commented, atomic)."""

import re
import tomllib
from pathlib import Path

import tomli_w

from ecuboost.atomicfile import write_bytes
from ecuboost.inputfile import check_regular

_TABLE = re.compile(r"^\[([A-Za-z0-9_.-]+)\]$")
_KEY = re.compile(r"^([A-Za-z0-9_-]+) = ")


def read_toml(path, error, what) -> dict:
    """TOML document at ``path``; ``error`` naming the file and ``what`` it should be."""
    check_regular(path, error)
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, expected a {what}") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise error(f"{path}: not a UTF-8 TOML text file") from None


def commented(text, comments) -> str:
    """tomli_w ``text`` with ``# comment`` lines above the dotted keys in ``comments``."""
    lines, table = [], ""
    for line in text.splitlines():
        match = _TABLE.match(line)
        if match:
            table = key = match.group(1)
        else:
            match = _KEY.match(line)
            key = (f"{table}.{match.group(1)}" if table else match.group(1)) if match else None
        if key in comments:
            lines.append(f"# {comments[key]}")
        lines.append(line)
    return "\n".join(lines) + "\n"


def toml_text(doc, comments=None, header=()) -> str:
    """``doc`` as TOML with ``header`` lines and per-key ``comments``, checked to parse back unchanged."""
    plain = tomli_w.dumps(doc)
    text = commented(plain, comments or {})
    if tomli_w.dumps(tomllib.loads(text)) != plain:
        raise ValueError("comments changed the TOML document")
    top = "".join(f"# {line}".rstrip() + "\n" for line in header)
    return top + ("\n" if top else "") + text


def write_toml(path, doc, comments=None, header=()) -> Path:
    """Write ``doc`` as commented TOML to ``path`` atomically; the path."""
    path = Path(path)
    return write_bytes(path, toml_text(doc, comments, header).encode())
