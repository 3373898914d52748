"""Reading the YAML input files (scenarios, sweep specs, map descriptions): every failure names the file.

A missing file, a directory, an unreadable, empty, oversized or binary file, invalid UTF-8, invalid YAML and
a top level that is not a mapping each raise `ConfigError` (or the subclass given) with a one-line message
that starts with the file name.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml

from gerona.errors import ConfigError
from gerona.input_limits import MAX_YAML_FILE_BYTES

#: A number as YAML 1.2 and Python write it; YAML 1.1 (PyYAML) reads ``5e-2`` or ``1e3`` as strings.
FLOAT_RE = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?")


def is_file(path: str | Path) -> bool:
    """``Path.is_file`` that is False (not an OSError) for names no file can have (too long, a NUL)."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False


def read_bytes(path: str | Path, what: str, *, error: type[ConfigError] = ConfigError, limit: int) -> bytes:
    """The bytes of an input file of at most ``limit`` bytes; ``what`` says what it is (e.g. "scenario")."""
    p = Path(path)
    if not is_file(p):
        try:
            folder = p.is_dir()
        except (OSError, ValueError):
            folder = False
        if folder:
            raise error(f"{p}: is a directory, not a {what} file")
        raise error(f"{p}: {what} file not found")
    try:
        size = p.stat().st_size
        if size > limit:
            raise error(f"{p}: the {what} file has {size} bytes, more than the limit of {limit}")
        return p.read_bytes()
    except OSError as exc:
        raise error(f"{p}: cannot read the {what} file: {exc.strerror or exc}") from None


def read_yaml(path: str | os.PathLike[str], what: str, *, error: type[ConfigError] = ConfigError) -> Any:
    """The YAML document of a text file (any top-level value)."""
    p = Path(path)
    raw = read_bytes(p, what, error=error, limit=MAX_YAML_FILE_BYTES)
    if b"\x00" in raw:
        raise error(f"{p}: not a text file (it contains NUL bytes); a {what} file is YAML text")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        msg = f"{p}: not UTF-8 text (invalid byte at offset {exc.start}); a {what} file is YAML"
        raise error(msg) from None
    if not text.strip():
        raise error(f"{p}: the {what} file is empty")
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        first = " ".join(str(exc).split())
        raise error(f"{p}: not valid YAML: {first}") from None
    except RecursionError:
        raise error(f"{p}: not valid YAML: nested too deeply") from None


def read_yaml_mapping(
    path: str | os.PathLike[str], what: str, *, error: type[ConfigError] = ConfigError
) -> dict[str, Any]:
    """The YAML mapping of a file; any other top level (a list, a number, a string) is refused."""
    data = read_yaml(path, what, error=error)
    if not isinstance(data, dict):
        raise error(f"{Path(path)}: a {what} file must be a YAML mapping (key: value), got {kind(data)}")
    bad = [k for k in data if not isinstance(k, str)]
    if bad:
        raise error(f"{Path(path)}: keys of a {what} file must be names, got {bad[0]!r}")
    return data


def kind(value: Any) -> str:
    """A type name for messages: "a list", "the number 3", "the text 'x'", "nothing"."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"the boolean {value}"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the text {value!r}"
    return f"a {type(value).__name__}"


def parse_float(value: Any) -> float | None:
    """A float from a number or a numeric string of the float grammar (``5e-2``, ``+1.5``, ``.5``);
    None for anything else (booleans, other strings, containers). The result may be non-finite only
    when the input number is."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        try:
            return float(value)
        except OverflowError:
            return None
    if isinstance(value, str) and FLOAT_RE.fullmatch(value.strip()):
        return float(value.strip())
    return None


#: Problems listed in one message (the rest are counted).
MAX_ERRORS_SHOWN = 5
#: Entries pydantic adds to an error's location for the members of a union (not field names).
_TYPE_TAGS = frozenset({"str", "int", "float", "bool", "none", "list", "dict", "tuple", "is-instance"})


def _is_tag(part: Any) -> bool:
    return isinstance(part, str) and (part in _TYPE_TAGS or "[" in part or part.startswith("constrained-"))


def format_validation_error(exc: Any, source: str, what: str) -> str:
    """One line for a pydantic ``ValidationError``: ``SOURCE: invalid WHAT: field.path: problem (got
    value); ...``. Field paths are dotted (list items by index); a `ParamError` raised by a validator
    extends the path by its own ``param``; union members' type tags are left out of the path."""
    from gerona.param_types import ParamError

    parts: list[str] = []
    for e in exc.errors():
        loc = [str(p) for p in e["loc"] if not _is_tag(p)]
        err = (e.get("ctx") or {}).get("error")
        if isinstance(err, ParamError):
            loc.append(err.param)
            msg, shown = err.detail, ""
        else:
            msg = e["msg"].removeprefix("Value error, ").removeprefix("Assertion failed, ")
            if e["type"] == "extra_forbidden":
                msg = "unknown field"
            elif e["type"] in ("model_type", "model_attributes_type", "dict_type"):
                msg = "expected a mapping (key: value)"
            elif e["type"] == "list_type":
                msg = "expected a list"
            val = e.get("input")
            hide = isinstance(val, dict | list) or e["type"] in ("missing", "value_error", "assertion_error")
            shown = "" if hide else f" (got {short_repr(val)})"
        line = f"{'.'.join(loc) or '(top level)'}: {' '.join(msg.split())}{shown}"
        if line not in parts:
            parts.append(line)
    more = f"; and {len(parts) - MAX_ERRORS_SHOWN} more" if len(parts) > MAX_ERRORS_SHOWN else ""
    return f"{source}: invalid {what}: " + "; ".join(parts[:MAX_ERRORS_SHOWN]) + more


def short_repr(value: Any, limit: int = 80) -> str:
    """``repr(value)`` cut to about ``limit`` characters (a message stays one readable line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def deep_merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``top`` laid over it: a mapping in both is merged key by key, any other value of
    ``top`` replaces ``base``'s (neither is changed)."""
    out = dict(base)
    for k, v in top.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out
