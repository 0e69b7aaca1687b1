"""The run fields of the command line: every :class:`etzd.RunConfig` field, the sensor's and the
controller's parameters, settable by a named flag or ``--set NAME=VALUE`` and sweepable by name.

The fields are read from ``config.py``'s source (its ``RunConfig`` class body), not by importing
it, so that parsing and ``--help`` load no numerical module; a field added to ``RunConfig`` gets
its flag (``--name-with-dashes``) and its ``--set`` / ``--param`` name without further CLI work.
Names are the glossary's: ``lambda`` for the field ``lam``.
"""

from __future__ import annotations

import argparse
import ast
import math
import re
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..defaults import FORMER_SENSOR_NAMES
from ..errors import EtzdError

__all__ = [
    "Field",
    "run_fields",
    "SENSOR_FIELDS",
    "CLI_NAMES",
    "RENAMED",
    "canonical",
    "FieldAction",
    "SetAction",
    "convert",
    "split_fields",
]

#: RunConfig fields the command line spells differently (the glossary's names).
CLI_NAMES = {"lam": "lambda"}
#: Sensor fields under their command-line (and CSV column) names: the :class:`etzd.Sensor` field names.
SENSOR_FIELDS = {
    "position_std": ("position_std", "float"),
    "orientation_std": ("orientation_std", "float"),
    "leg_length_std": ("leg_length_std", "float"),
    "twist": ("twist", "str"),
    "twist_filter": ("twist_filter", "float"),
    "seed": ("seed", "int | None"),
}
#: Former names still accepted (flag, ``--set``, ``--param``), each with a warning naming the new one.
RENAMED = FORMER_SENSOR_NAMES
#: Fields that no flag sets directly (``options`` are given by name, ``sensor`` by its fields).
_COMPOSITE = {"options", "sensor", "task_options"}
#: ``--set task.NAME=VALUE``: a keyword argument of the task's factory (``RunConfig.task_options``).
TASK_PREFIX = "task."


@dataclass(frozen=True)
class Field:
    """One RunConfig field: its command-line name, annotation (as written), default (``None`` too)
    and the first sentence of its description in ``RunConfig``'s docstring (for ``--help``)."""

    field: str
    name: str
    annotation: str
    default: Any
    required: bool
    doc: str = ""


def _field_docs(docstring: str) -> dict[str, str]:
    """``{field: its description's first sentence}`` from a numpydoc Parameters section."""
    lines = docstring.splitlines()
    try:
        start = lines.index("Parameters") + 2
    except ValueError:
        return {}
    docs: dict[str, str] = {}
    names: list[str] = []
    for line in lines[start:]:
        if line and not line.startswith(" "):
            if line.strip("-") == "" or " : " not in line:
                break  # the next section
            names = [n.strip() for n in line.split(" : ")[0].split(",")]
            continue
        if names and line.strip():
            for name in names:
                docs[name] = (docs.get(name, "") + " " + line.strip()).strip()
    return {name: _first_sentence(text) for name, text in docs.items()}


def _first_sentence(text: str) -> str:
    """``text``'s first sentence or clause, without reST markup (roles, literals, references)."""
    text = re.sub(r"(?::\w+)+:`~?([^`]+)`", r"\1", text).replace("``", "")
    text = re.split(r"(?<=[a-z)])\. (?=[A-Z])|; ", text)[0]
    return re.sub(r"\s*\([^()]*\)$", "", text.rstrip(".")) or text


@lru_cache(maxsize=1)
def run_fields() -> dict[str, Field]:
    """The settable RunConfig fields by command-line name, in declaration order (read from the source)."""
    source = (Path(__file__).resolve().parents[1] / "config.py").read_text(encoding="utf-8")
    cls = next(node for node in ast.parse(source).body if isinstance(node, ast.ClassDef) and node.name == "RunConfig")
    docs = _field_docs(ast.get_docstring(cls) or "")
    out = {}
    for node in cls.body:
        if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
            continue
        field = node.target.id
        if field in _COMPOSITE:
            continue
        default, required = None, node.value is None
        if node.value is not None:
            try:
                default = ast.literal_eval(node.value)
            except ValueError:  # defaults.X, field(default=None): shown as the expression
                default = _default_text(node.value)
        name = CLI_NAMES.get(field, field)
        out[name] = Field(field, name, ast.unparse(node.annotation), default, required, docs.get(field, ""))
    return out


def _default_text(node: ast.expr) -> Any:
    if isinstance(node, ast.Call) and any(k.arg == "default" for k in node.keywords):
        value = next(k.value for k in node.keywords if k.arg == "default")
        return ast.literal_eval(value)
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "defaults":
        from .. import defaults

        return getattr(defaults, node.attr)
    return ast.unparse(node)


def _number(text: str, flag: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise EtzdError(f"{flag}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise EtzdError(f"{flag}: expected a finite number, got {text!r}")
    return value


def convert(text: str, annotation: str, flag: str) -> Any:
    """``text`` as a value of a field annotated ``annotation`` (``"float | None"``, ``"int"``, ...)."""
    kinds = {part.strip() for part in annotation.split("|")}
    if "None" in kinds and text.strip().lower() in ("none", ""):
        return None
    if "float" in kinds:
        return _number(text, flag)
    if "int" in kinds:
        value = _number(text, flag)
        if value != int(value):
            raise EtzdError(f"{flag}: expected a whole number, got {text!r}")
        return int(value)
    if "bool" in kinds:
        if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
            raise EtzdError(f"{flag}: expected true or false, got {text!r}")
        return text.lower() in ("true", "1", "yes")
    if "tuple" in kinds:
        return tuple(_number(part, flag) for part in text.split(","))
    return text


def canonical(name: str, flag: str) -> str:
    """``name`` under its current spelling: a :data:`RENAMED` one becomes its new name, with a one-line
    warning on stderr naming ``flag`` and the replacement."""
    new = RENAMED.get(name)
    if new is None:
        return name
    replacement = f"--{new.replace('_', '-')}" if flag.startswith("--") and " " not in flag else new
    print(f"etzd: warning: {flag} is deprecated; use {replacement}", file=sys.stderr)
    return new


class FieldAction(argparse.Action):
    """Store a field's text under its name in ``namespace.fields`` (``{name: (text, flag)}``)."""

    def __init__(self, option_strings, dest, field: str, **kwargs) -> None:
        super().__init__(option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, **kwargs)
        self.field = field

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        fields = dict(getattr(namespace, "fields", None) or {})
        flag = option_string or self.option_strings[0]
        fields[canonical(self.field, flag)] = (str(values), flag)
        namespace.fields = fields


class SetAction(argparse.Action):
    """``--set NAME=VALUE``: a field, a sensor field or a controller parameter by name."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        name, sep, text = str(values).partition("=")
        name = name.strip().replace("-", "_")
        if not sep or not name:
            parser.error(f"--set: expected NAME=VALUE, got {values!r}")
        fields = dict(getattr(namespace, "fields", None) or {})
        flag = f"--set {name}"
        fields[CLI_NAMES.get(name, canonical(name, flag))] = (text.strip(), flag)
        namespace.fields = fields


def split_fields(given: dict[str, tuple[str, str]]) -> tuple[dict, dict, dict, dict]:
    """The given fields as ``(RunConfig kwargs, Sensor kwargs, controller options, flags by name)``."""
    fields = run_fields()
    config: dict[str, Any] = {}
    sensor: dict[str, Any] = {}
    options: dict[str, Any] = {}
    flags = {name: flag for name, (_, flag) in given.items()}
    for name, (text, flag) in given.items():
        if name in ("task", "controller", "platform"):
            raise EtzdError(f"{flag}: give the {name} with --{name}")
        if name.startswith(TASK_PREFIX) and name != TASK_PREFIX:
            config.setdefault("task_options", {})[name[len(TASK_PREFIX) :]] = _number(text, flag)
        elif name in fields:
            config[fields[name].field] = convert(text, fields[name].annotation, flag)
        elif name in SENSOR_FIELDS:
            key, annotation = SENSOR_FIELDS[name]
            sensor[key] = convert(text, annotation, flag)
        else:
            options[name] = _number(text, flag)
    return config, sensor, options, flags
