"""The DAM's parameters and faults as rows (name, default, meaning) for ``--list-params`` and
``--list-faults``, read from the dataclasses themselves and their field comments, so the
listing can never disagree with the code.
"""

from __future__ import annotations

import dataclasses
import inspect
import io
import re
import tokenize

_FIELD = re.compile(r"^\s+(\w+)\s*:")


def _comments(cls: type) -> dict[str, str]:
    """Field name -> its trailing comment (continuation comment lines appended)."""
    out: dict[str, str] = {}
    current = None
    for tok in tokenize.generate_tokens(io.StringIO(inspect.getsource(cls)).readline):
        if tok.type == tokenize.COMMENT:
            match = _FIELD.match(tok.line)
            text = tok.string.lstrip("#").strip()
            if text.startswith("---"):  # a section heading, not a field's note
                current = None
                continue
            if match and match.group(1) in out:
                continue
            if match:
                current = match.group(1)
                out[current] = text
            elif current is not None and tok.line.strip().startswith("#") and out[current]:
                out[current] += " " + text
        elif tok.type == tokenize.NAME and tok.start[1] == 4:
            current = None
    return out


def _rows(cls: type) -> list[tuple[str, str, str]]:
    notes = _comments(cls)
    rows = []
    for f in dataclasses.fields(cls):
        default = f.default
        shown = f"{default:g}" if isinstance(default, float) else str(default)
        rows.append((f.name, shown, notes.get(f.name, "")))
    return rows


def param_rows() -> list[tuple[str, str, str]]:
    """Every DamConfig field: ``--param NAME=VALUE`` sets it."""
    from shapec.formers.dam.config import DamConfig

    return _rows(DamConfig)


def fault_rows() -> list[tuple[str, str, str]]:
    """Every fault: ``--fault NAME=VALUE`` sets it (``loss`` sets both message channels)."""
    from shapec.formers.dam.faults import FaultSpec

    rows = _rows(FaultSpec)
    rows.insert(0, ("loss", "0", "sets swarm_loss and bus_loss together"))
    return rows
