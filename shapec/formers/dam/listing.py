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
    """Field name -> its note: the comment trailing its line, with the comment lines after it
    appended; a field whose line has no comment takes the comment lines just above it."""
    out: dict[str, str] = {}
    current: str | None = None  # the last field with a trailing comment
    field: str | None = None  # the field whose line is being read
    commented = False  # that line has a trailing comment
    pending: list[str] = []  # comment lines since the last field line
    for tok in tokenize.generate_tokens(io.StringIO(inspect.getsource(cls)).readline):
        if tok.type == tokenize.NAME and tok.start[1] == 4:
            if _FIELD.match(tok.line):
                field, commented = tok.string, False
            else:  # the fields are over (a method, a property)
                current, pending = None, []
        elif tok.type == tokenize.COMMENT:
            text = tok.string.lstrip("#").strip()
            if text.startswith("---"):  # a section heading, not a field's note
                current, pending = None, []
            elif field is not None and not commented:  # trailing the field's line
                if current is not None and pending:
                    out[current] += " " + " ".join(pending)
                current, commented, pending = field, True, []
                out.setdefault(field, text)
            elif tok.start[1] == 4:  # a comment line between the fields
                pending.append(text)
        elif tok.type == tokenize.NEWLINE and field is not None:
            if not commented:  # the lines above are this field's note
                out.setdefault(field, " ".join(pending))
                current, pending = None, []
            field = None
    if current is not None and pending:
        out[current] += " " + " ".join(pending)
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
    from shapec.formers.dam.faults import SHOWN, FaultSpec, fault_names

    names = {**{n: n for n in fault_names()}, "bearing_noise_deg": "bearing_noise", **SHOWN}
    rows = [(names[name], *rest) for name, *rest in _rows(FaultSpec) if name in names]
    rows.insert(0, ("loss", "0", "sets swarm_loss and bus_loss together"))
    return rows
