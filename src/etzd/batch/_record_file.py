"""A stored record's text, written fast, and its file, written atomically with few system calls
(:class:`etzd.batch.RunStore`)."""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import stat
from collections.abc import Callable
from json.encoder import c_encode_basestring_ascii as _c_quote
from json.encoder import c_make_encoder as _c_make_encoder
from json.encoder import encode_basestring_ascii as _quote
from pathlib import Path

from .._io import atomic_write_text

__all__ = ["write_record", "indented_json"]

_written = itertools.count()


#: Types of the values :func:`indented_json` writes itself (anything else is left to ``json``).
_SCALARS = frozenset({str, int, float, bool, type(None)})
_FLAT: dict[int, Callable[[object], str]] = {}
_SAMPLE = {"a": [1, 2.5, "x\u00e9", None, True], "b": {"c": -0.0, "d": False}}


class _Unusual(Exception):
    """A value :func:`indented_json` leaves to :func:`json.dumps` (a non-string key, a tuple, a NaN, ...)."""


def _refuse(value):
    raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")


def _flat(level: int) -> Callable[[object], str]:
    """Compact JSON of a dict or list of scalars, its items separated by a newline and ``level`` spaces.

    json's C encoder, made once per depth (``JSONEncoder.encode`` makes one per call); the standard
    encoder where that one is absent or does not write what the standard one writes.
    """
    flat = _FLAT.get(level)
    if flat is None:
        standard = json.JSONEncoder(sort_keys=True, allow_nan=False, separators=(",\n" + " " * level, ": ")).encode
        flat = standard
        if _c_make_encoder is not None and _quote is _c_quote:
            try:
                made = _c_make_encoder(None, _refuse, _quote, None, ": ", ",\n" + " " * level, True, False, False)

                def fast(value, made=made):
                    return "".join(made(value, 0))

                if fast(_SAMPLE) == standard(_SAMPLE):
                    flat = fast
            except Exception:  # another signature: the standard encoder
                pass
        _FLAT[level] = flat
    return flat


def _wrapped(text: str, level: int, inner: int) -> str:
    """``{...}`` or ``[...]`` of the compact ``text``, with the newlines an indented text has at its ends."""
    return text[0] + "\n" + " " * inner + text[1:-1] + "\n" + " " * level + text[-1]


def _encode(value, level: int, out: list) -> None:
    kind = type(value)
    inner = level + 1
    if kind is dict:
        if not value:
            out.append("{}")
            return
        if not all(type(k) is str for k in value):
            raise _Unusual  # json converts such a key, then sorts
        if all(type(v) in _SCALARS for v in value.values()):
            out.append(_wrapped(_flat(inner)(value), level, inner))
            return
        # runs of scalar items written by the C encoder, the dicts and lists between them here
        out.append("{\n" + " " * inner)
        separator = ",\n" + " " * inner
        run: dict = {}
        first = True
        for key in sorted(value):
            item = value[key]
            if type(item) in _SCALARS:
                run[key] = item
                continue
            if not first:
                out.append(separator)
            if run:
                out.append(_flat(inner)(run)[1:-1] + separator)
                run = {}
            out.append(_quote(key) + ": ")
            _encode(item, inner, out)
            first = False
        if run:
            out.append(("" if first else separator) + _flat(inner)(run)[1:-1])
        out.append("\n" + " " * level + "}")
    elif kind is list:
        if not value:
            out.append("[]")
        elif all(type(v) in _SCALARS for v in value):
            out.append(_wrapped(_flat(inner)(value), level, inner))
        else:
            out.append("[\n" + " " * inner)
            for i, item in enumerate(value):
                if i:
                    out.append(",\n" + " " * inner)
                _encode(item, inner, out)
            out.append("\n" + " " * level + "]")
    elif kind in _SCALARS:
        out.append(_flat(inner)(value))
    else:
        raise _Unusual


def indented_json(value) -> str:
    """``json.dumps(value, sort_keys=True, allow_nan=False, indent=1)``, the same text, written faster.

    ``json`` writes an indented text with its pure-Python encoder; a record (dicts of string keys,
    lists, strings, numbers) is written here with its C encoder for every dict of scalars, and
    recursion for the rest.  Anything else (a tuple, a key that is not a string, a NaN, another type)
    is left to :func:`json.dumps`, which gives the same text or raises its own error.

    Parameters
    ----------
    value : object
        What to encode (a record).

    Returns
    -------
    str
        The text, without a final newline.
    """
    out: list[str] = []
    try:
        _encode(value, 0, out)
    except (_Unusual, ValueError, TypeError, RecursionError):
        return json.dumps(value, sort_keys=True, allow_nan=False, indent=1)
    return "".join(out)


def write_record(path: Path, text: str) -> None:
    """Write a record's text atomically: a new file beside ``path``, then renamed over it.

    Where ``path`` is absent or a regular file (a store's own records), with the few system calls
    that takes; anything else there, or a failure, goes through :func:`etzd._io.atomic_write_text`
    (which follows a link, refuses what is not a regular file and names the path in its errors).
    """
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        mode = None
    except OSError:
        mode = 0
    if mode is None or stat.S_ISREG(mode):
        tmp = path.with_name(f".{path.name}.{os.getpid()}-{next(_written)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the mode ``open`` gives, less the umask
        except OSError:
            fd = None
        if fd is not None:
            try:
                with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
                    handle.write(text)
                os.replace(tmp, path)
                return
            except OSError:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
    atomic_write_text(path, text)
