"""Reading TOML input files (calibrations, scenarios, model files) with errors that name the file."""

import tomllib


def read_toml(path, error, what) -> dict:
    """Return the TOML document at ``path``; raise ``error`` (an EcuboostError class) naming the file and ``what`` it should be."""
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
