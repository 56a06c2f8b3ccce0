"""The one reader of model files: the engine's own TOML parser (TOML 1.1, the one ``ha.load``
reads a model with), for every layer of the package that reads a model file's tables — the
exporters, the symbolic layer, ``info``, ``view``, the simulation's defaults — so that a file
that loads reads the same everywhere (a byte-order mark, TOML 1.1's trailing commas in
inline tables and ``\\x41`` escapes included). Errors are ``ModelError``, one line naming
the file, the line and the field."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def loads(text: str, file: str = "<string>", parse_float: Callable[[str], Any] | None = None) -> dict:
    """``text`` parsed as a TOML document. ``parse_float`` gets each float's shortest
    round-trip text (``repr``), as ``tomllib``'s does the text written (the same decimal for
    any number written with up to 15 significant digits)."""
    from . import _core

    doc = _core.parse_toml(text, file)
    return doc if parse_float is None else _floats(doc, parse_float)


def document(arm) -> dict:
    """The model file of ``arm`` (``arm.source``) as a TOML document; ``{}`` when it has none."""
    return {} if arm.source is None else loads(arm.source, arm.file)


def _floats(x, parse_float):
    if isinstance(x, float):
        return parse_float(repr(x))
    if isinstance(x, dict):
        return {k: _floats(v, parse_float) for k, v in x.items()}
    if isinstance(x, list):
        return [_floats(v, parse_float) for v in x]
    return x
