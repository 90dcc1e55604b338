"""JSON (de)serialisation of the project's frozen config dataclasses, with type checks."""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")


def to_dict(config: Any) -> dict[str, Any]:
    """Plain-JSON view of a config (tuples become lists)."""
    return _json_ready(dataclasses.asdict(config))


def _json_ready(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    return value


def from_dict(cls: type[T], data: dict[str, Any]) -> T:
    """Rebuild a (nested) config dataclass from :func:`to_dict` output, checking every field."""
    if not isinstance(data, dict):
        raise ValueError(f"{cls.__name__} must be a JSON object, got {data!r}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    kwargs = {}
    for key, value in data.items():
        if key not in names:
            raise ValueError(f"unknown field {cls.__name__}.{key}; known: {', '.join(names)}")
        kwargs[key] = _coerce(f"{cls.__name__}.{key}", hints[key], value)
    return cls(**kwargs)


def _coerce(name: str, annotation: Any, value: Any) -> Any:
    """Check and convert a JSON value to the field's declared type."""
    if dataclasses.is_dataclass(annotation):
        return from_dict(annotation, value)  # type: ignore[arg-type]
    origin = typing.get_origin(annotation)
    if origin is types.UnionType and type(None) in typing.get_args(annotation):  # X | None
        if value is None:
            return None
        (inner,) = (a for a in typing.get_args(annotation) if a is not type(None))
        return _coerce(name, inner, value)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ValueError(f"{name} must be a list, got {value!r}")
        inner = typing.get_args(annotation)[0]
        return tuple(_coerce(name, inner, v) for v in value)
    if origin is typing.Literal:
        if value not in typing.get_args(annotation):
            choices = ", ".join(repr(c) for c in typing.get_args(annotation))
            raise ValueError(f"{name} must be one of {choices}, got {value!r}")
        return value
    if annotation is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false, got {value!r}")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{name} must be an integer, got {value!r}")
        return value
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{name} must be a number, got {value!r}")
        return float(value)
    if annotation is str and not isinstance(value, str):
        raise ValueError(f"{name} must be text, got {value!r}")
    return value


def write_json(path: Path, config: Any) -> None:
    """Write a config as indented JSON."""
    Path(path).write_text(json.dumps(to_dict(config), indent=2))


def read_json(path: Path, cls: type[T]) -> T:
    """Read a config written by :func:`write_json`, with a clear error when it is unusable."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not valid JSON ({err})") from err
    return from_dict(cls, data)
