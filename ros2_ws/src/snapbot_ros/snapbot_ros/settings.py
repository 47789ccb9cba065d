"""Node settings: one typed dataclass per node, its defaults in the package's
config/<node>.yaml, checked the same way at start-up and at every change.

The YAML files are in the ros__parameters form that `--ros-args --params-file`
reads, so one file documents the defaults and overrides them on a robot. A
settings class says each value's type and what makes it wrong; a node declares
one parameter per field (snapbot_ros.node_parameters). ROS-free, so cores, scripts
and tests read the same defaults without rclpy.
"""
from __future__ import annotations

import copy
import dataclasses
import math
import typing
from functools import lru_cache
from pathlib import Path
from typing import ClassVar

import yaml

from snapbot_description.joints import share_dir


@lru_cache(maxsize=None)
def _read(path: str) -> dict:
    with open(path) as f:
        data = yaml.safe_load(f) or {}
    for section in data.values():
        if isinstance(section, dict) and 'ros__parameters' in section:
            return dict(section['ros__parameters'])
    raise ValueError(f'{path}: no ros__parameters section')


def node_defaults(package: str, filename: str) -> dict:
    """The ros__parameters of the first node section of PACKAGE/config/FILENAME."""
    return copy.deepcopy(_read(str(Path(share_dir(package)) / 'config' / filename)))


@lru_cache(maxsize=None)
def yaml_descriptions(path: str) -> dict[str, str]:
    """Each parameter's comments in a ros__parameters YAML: the comment lines
    right above it, its own line's comment and the deeper-indented comment
    lines under it, joined. The YAML's comments are the parameters' one
    documentation; this hands them to ParameterDescriptor.description."""
    out: dict[str, str] = {}
    above: list[str] = []
    key, key_indent = None, None
    for raw in Path(path).read_text().splitlines():
        stripped = raw.strip()
        indent = len(raw) - len(raw.lstrip())
        if not stripped:
            above, key = [], None
        elif stripped.startswith('#'):
            text = stripped.lstrip('#').strip().strip('-').strip()  # '# --- group ---' too
            if key is not None and indent > key_indent:
                out[key] = f'{out[key]} {text}'.strip()
            else:
                above.append(text)
                key = None
        elif ':' in stripped and not stripped.startswith('-') and indent >= 4:
            name, _, rest = stripped.partition(':')
            inline = rest.partition(' #')[2].strip() if ' #' in rest else ''
            key, key_indent = name.strip(), indent
            out[key] = ' '.join(above + ([inline] if inline else []))
            above = []
        else:
            above, key = [], None
    return out


def node_descriptions(package: str, filename: str) -> dict[str, str]:
    """{parameter: its YAML comments} of PACKAGE/config/FILENAME ('' where it has none)."""
    return dict(yaml_descriptions(str(Path(share_dir(package)) / 'config' / filename)))


def parse_overrides(items, option: str = '--set') -> dict:
    """['name=value', ...] from a command line -> {name: value}, each value read as YAML."""
    out = {}
    for item in items or []:
        name, eq, value = item.partition('=')
        name = name.strip()
        require(bool(eq and name), f'{option} {item!r}: expected NAME=VALUE')
        out[name] = yaml.safe_load(value)
    return out


def require(ok: bool, reason: str) -> None:
    """The one way a check refuses: ValueError with the reason the user sees."""
    if not ok:
        raise ValueError(reason)


def one_of(name: str, value: str, choices) -> None:
    """Refuse a value that is none of ``choices``, naming them."""
    names = [repr(c) for c in choices]
    require(value in choices, f'{name} must be {", ".join(names[:-1])} or {names[-1]}, got {value!r}')


def _number(name: str, v, kind: type):
    what = 'an integer' if kind is int else 'a number'
    require(isinstance(v, (int, float)) and not isinstance(v, bool), f'{name} must be {what}, got {v!r}')
    if kind is int:
        require(v == int(v), f'{name} must be an integer, got {v!r}')
        return int(v)
    require(math.isfinite(v), f'{name} must be a finite number, got {v!r}')
    return float(v)


def _coerce(name: str, v, kind):
    """v as the field's type (int, float, bool, str, tuple[X, ...]); the error names the field."""
    if typing.get_origin(kind) is tuple:
        item = typing.get_args(kind)[0]
        if v is None:  # `[]` in a --params-file: the YAML gives ROS no type, so no value
            return ()
        require(not isinstance(v, (str, bytes, bool, int, float)) and v is not None and hasattr(v, '__iter__'),
                f'{name} must be a list, got {v!r}')
        return tuple(_coerce(f'{name}[{i}]', x, item) for i, x in enumerate(v))
    if kind in (int, float):
        return _number(name, v, kind)
    if kind is bool:
        require(isinstance(v, bool), f'{name} must be true or false, got {v!r}')
        return v
    if kind is str:  # `-p camera_device:=0` arrives as an int
        require(isinstance(v, (str, int)) and not isinstance(v, bool), f'{name} must be a string, got {v!r}')
        return str(v)
    raise TypeError(f'{name}: unsupported settings type {kind!r}')


class NodeSettings:
    """Base of a node's settings: a frozen dataclass whose fields are its parameters.

    A subclass names its YAML (CONFIG = (package, file)), the fields that
    cannot change while the node runs (READ_ONLY), and refuses what the node
    must not run with in check() (`require`). Fields have no defaults in code:
    the YAML holds them, and from_values() starts from it.
    """

    CONFIG: ClassVar[tuple[str, str]]
    READ_ONLY: ClassVar[frozenset[str]] = frozenset()
    #: Inclusive [low, high] of numeric fields, in the field's unit: checked
    #: before check(), and the node declares them as the parameter's range,
    #: so `ros2 param describe` shows them (and NaN or inf is refused).
    RANGES: ClassVar[dict[str, tuple[float, float]]] = {}

    def check(self) -> None:
        """Raise ValueError(reason) for a combination of values the node must not run with."""

    @classmethod
    def check_range(cls, name: str, value) -> None:
        """Refuse a value outside the field's RANGES entry, if it has one."""
        if name in cls.RANGES:
            lo, hi = cls.RANGES[name]
            require(lo <= value <= hi, f'{name} must be in [{lo:g}, {hi:g}], got {value!r}')

    @classmethod
    def descriptions(cls) -> dict[str, str]:
        """Each field's meaning: its comments in the YAML."""
        return node_descriptions(*cls.CONFIG)

    @classmethod
    def types(cls) -> dict[str, type]:
        hints = typing.get_type_hints(cls)
        return {f.name: hints[f.name] for f in dataclasses.fields(cls)}

    @classmethod
    def defaults(cls) -> dict:
        """The YAML's values; it holds every field and nothing else."""
        d = node_defaults(*cls.CONFIG)
        names = set(cls.types())
        if set(d) != names:
            raise ValueError(f'{cls.CONFIG[0]}/config/{cls.CONFIG[1]} does not match {cls.__name__}: '
                             f'missing {sorted(names - set(d))}, unknown {sorted(set(d) - names)}')
        return d

    @classmethod
    def from_values(cls, values: dict | None = None, **overrides):
        """The YAML's values with these on top, typed and checked (ValueError: why not)."""
        values = {**cls.defaults(), **(values or {}), **overrides}
        types = cls.types()
        unknown = sorted(set(values) - set(types))
        require(not unknown, f'unknown {cls.__name__} fields: {unknown}')
        settings = cls(**{k: _coerce(k, v, types[k]) for k, v in values.items()})
        for name in cls.RANGES:
            cls.check_range(name, getattr(settings, name))
        settings.check()
        return settings

    def replace(self, **changes):
        """A checked copy with some values changed (ValueError: why not)."""
        return type(self).from_values({**self.as_dict(), **changes})

    def as_dict(self) -> dict:
        """Field values as ROS parameter values (lists for tuples)."""
        return {f.name: list(v) if isinstance(v := getattr(self, f.name), tuple) else v
                for f in dataclasses.fields(self)}

    def __getitem__(self, name: str):
        return getattr(self, name)
