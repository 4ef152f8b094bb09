"""Reading the project's TOML files (cart, scenario, backup) with one-line errors."""

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

from .errors import InputFileError


def read_toml(path, what):
    """The parsed document of `path`; `what` names the kind of file in the errors
    ("cart file", "scenario file", ...).  Every failure is an InputFileError of one
    line that names the file."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise InputFileError("%s: no such %s" % (path, what)) from None
    except OSError as exc:
        raise InputFileError("%s: cannot read: %s" % (path, exc.strerror)) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError("%s: not valid TOML: %s" % (path, exc)) from None
