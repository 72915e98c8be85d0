"""The generic checks of a JSON document that every reader of the project's files shares
(missions, plans, fleets, GIS features): reading a file with its reason for failing, a JSON
path in the project's spelling, the JSON Schemas of `common/files/schemas/` with their failures
in the project's words, and non-finite numbers."""
from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path

import jsonschema

from common.errors import Problem

__all__ = ["json_path", "json_type", "non_finite_problems", "read_json", "schema_problems"]

_SCHEMA_DIR = Path(__file__).resolve().parent / "schemas"
_ID_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")
# Schema failures after which the document can still be built into a Mission for the
# positional checks (bounds and uniqueness do not change the shape of the data).
_NON_BLOCKING = frozenset(
    {"minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum", "uniqueItems", "minLength", "additionalProperties"}
)


def json_path(parts: Iterable[str | int]) -> str:
    """`["tasks", 3, "zone"]` -> `tasks[3].zone`; keys that are not identifiers are quoted."""
    text = ""
    for part in parts:
        if isinstance(part, int):
            text += f"[{part}]"
        elif _ID_RE.match(part):
            text += f".{part}" if text else part
        else:
            text += f"[{json.dumps(part)}]"
    return text


def read_json(path: str | Path) -> tuple[object | None, list[Problem]]:
    """Parse a JSON file: (document, []) or (None, [the reason it could not be read]).

    A malformed text is reported with its line and column; a missing, unreadable or non-UTF-8
    file with the operating system's reason.
    """
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except FileNotFoundError:
        return None, [Problem("", "cannot read the file: no such file")]
    except IsADirectoryError:
        return None, [Problem("", "cannot read the file: it is a directory")]
    except OSError as error:
        return None, [Problem("", f"cannot read the file: {error.strerror or error}")]
    except UnicodeDecodeError as error:
        return None, [Problem("", f"the file is not UTF-8 text (byte {error.start})")]
    try:
        return json.loads(text), []
    except json.JSONDecodeError as error:
        return None, [Problem("", f"invalid JSON at line {error.lineno}, column {error.colno}: {error.msg}")]


@lru_cache(maxsize=None)
def _validator(name: str) -> jsonschema.protocols.Validator:
    # Next to this module (not importlib.resources: under pytest `common` may resolve as a
    # namespace package that also spans tests/common).
    text = (_SCHEMA_DIR / name).read_text(encoding="utf-8")
    schema = json.loads(text)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def _describe(value: object) -> str:
    text = json.dumps(value, allow_nan=True)
    return text if len(text) <= 40 else text[:37] + "..."


def json_type(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


_TYPE_NAMES = {
    "object": "an object",
    "array": "an array",
    "string": "a string",
    "number": "a number",
    "integer": "an integer",
    "boolean": "a boolean",
    "null": "null",
}


def _schema_error_problems(error: jsonschema.ValidationError) -> list[Problem]:
    """One schema failure in the project's words: what was expected, what came, where."""
    where = list(error.absolute_path)
    value = error.instance
    schema = error.schema if isinstance(error.schema, Mapping) else {}
    title = schema.get("title")
    kind = error.validator
    expected = error.validator_value
    if kind == "required":
        missing = error.message.split("'")[1] if "'" in error.message else str(expected)
        return [Problem(json_path(where), f"missing required key '{missing}'")]
    if kind == "additionalProperties" and isinstance(value, dict):
        known = set(schema.get("properties", {}))
        return [Problem(json_path([*where, key]), "unknown key") for key in value if key not in known]
    if kind == "type":
        names = [expected] if isinstance(expected, str) else list(expected)
        message = f"expected {' or '.join(_TYPE_NAMES.get(n, n) for n in names)}, got {json_type(value)}"
        if not isinstance(value, (dict, list)):
            message += f" ({_describe(value)})"
    elif kind == "enum":
        message = f"expected one of {', '.join(_describe(v) for v in expected)}; got {_describe(value)}"
    elif kind == "const":
        message = f"expected {_describe(expected)}, got {_describe(value)}"
    elif kind == "minimum":
        message = f"must be at least {expected}, got {_describe(value)}"
    elif kind == "maximum":
        message = f"must be at most {expected}, got {_describe(value)}"
    elif kind == "exclusiveMinimum":
        message = f"must be greater than {expected}, got {_describe(value)}"
    elif kind == "exclusiveMaximum":
        message = f"must be less than {expected}, got {_describe(value)}"
    elif kind == "minItems" and isinstance(value, list):
        message = f"too few items: expected at least {expected}, got {len(value)}"
    elif kind == "maxItems" and isinstance(value, list):
        message = f"too many items: expected at most {expected}, got {len(value)}"
    elif kind == "minLength":
        message = "must not be empty"
    elif kind == "uniqueItems" and isinstance(value, list):
        seen: list[object] = []
        repeated: list[object] = []
        for item in value:
            if item in seen and item not in repeated:
                repeated.append(item)
            seen.append(item)
        message = f"duplicate items: {', '.join(_describe(v) for v in repeated)}"
    else:
        message = error.message
    if title:
        message = f"{title}: {message}"
    return [Problem(json_path(where), message)]


def _path_key(error: jsonschema.ValidationError) -> tuple[tuple[int, int, str], ...]:
    return tuple((0, p, "") if isinstance(p, int) else (1, 0, p) for p in error.absolute_path)


def schema_problems(schema_name: str, data: object) -> tuple[list[Problem], bool]:
    """Check `data` against `common/files/schemas/<schema_name>`: (problems, structurally_sound).

    `structurally_sound` is False when some failure (a wrong type, a missing key, a bad enum)
    means the data cannot be built into objects; bounds and uniqueness failures leave it True.
    """
    errors = sorted(_validator(schema_name).iter_errors(data), key=_path_key)
    problems = [p for e in errors for p in _schema_error_problems(e)]
    sound = all(e.validator in _NON_BLOCKING for e in errors)
    return problems, sound


def non_finite_problems(data: object, where: tuple[str | int, ...] = ()) -> list[Problem]:
    """Every NaN or infinite number in a JSON document (Python's json accepts them)."""
    if isinstance(data, float) and not math.isfinite(data):
        return [Problem(json_path(where), f"not a finite number ({data})")]
    if isinstance(data, dict):
        return [p for k, v in data.items() for p in non_finite_problems(v, (*where, str(k)))]
    if isinstance(data, list):
        return [p for i, v in enumerate(data) for p in non_finite_problems(v, (*where, i))]
    return []
