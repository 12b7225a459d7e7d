"""Help that reads like a manual: metavars for people, not Python types, on every command.

typer shows a parameter's Python type where no metavar is given (``--json <bool>``,
``<list[Path]>``, ``{file}`` in usage lines). The command and group classes here give every
parameter without a metavar of its own a plain one when the command is built: nothing after
a flag, ``FILE``-style names for arguments, ``N``, ``X``, ``TEXT``, ``PATH`` or the choices
``a|b`` for options. ``shapec.cli.main`` installs them on every registered command.
"""

from __future__ import annotations

from typing import Any

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup

#: Metavars by the type typer would otherwise print.
TYPE_METAVARS: dict[str, str] = {"int": "N", "float": "X", "str": "TEXT", "Path": "PATH"}


def metavar_for(param: Any) -> str | None:
    """The metavar to give ``param``, or None to keep what it has."""
    if param.metavar is not None:
        return None
    if getattr(param, "is_flag", False):
        return ""
    if param.param_type_name == "argument":
        name = (param.name or "arg").upper()
        return f"{name}..." if param.nargs != 1 else name
    desc = param.type_descriptor
    if desc.is_choice and desc.choices is not None:
        return "|".join(str(getattr(c, "value", c)) for c in desc.choices)
    if desc.is_path:
        return "PATH"
    bare = param.bare_type()
    bare = bare.removeprefix("list[").removesuffix("]")
    return TYPE_METAVARS.get(bare, "VALUE")


class PlainArgument(TyperArgument):
    """An argument shown by its metavar alone: no type column, and in the usage line ``FILE``
    (required), ``[FILE]`` (optional), ``FILES...`` (many) instead of typer's ``{file}``."""

    def display_type_rich(self, ctx: Any) -> str | None:
        return None

    def _usage_display_name(self) -> str:
        name = self.display_name_raw
        if " " in name or name.startswith("["):  # written out by the command itself
            return name
        if self.nargs != 1 and not name.endswith("..."):
            name += "..."
        return name if self.required else f"[{name}]"


def polish(command: Any) -> None:
    """Give every parameter of ``command`` a plain metavar (see the module docstring)."""
    for param in command.params:
        metavar = metavar_for(param)
        if metavar is not None:
            param.metavar = metavar
        if isinstance(param, TyperArgument) and type(param) is TyperArgument:
            param.__class__ = PlainArgument  # same state, plainer help


class _Manual:
    """The help conventions of commands and groups alike: plain metavars, none after
    ``--help``."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        polish(self)

    def get_help_option(self, ctx: Any) -> Any:
        option = super().get_help_option(ctx)  # type: ignore[misc]
        if option is not None:
            option.metavar = ""
        return option


class ManualCommand(_Manual, TyperCommand):
    """A command whose help shows plain metavars, and none after ``--help``."""


class ManualGroup(_Manual, TyperGroup):
    """A group (``shapec``, ``shapec examples``) with the same help conventions."""


def install(app: typer.Typer) -> None:
    """Make every command and sub-group registered on ``app`` use the classes above."""
    if _default(app.info.cls, TyperGroup):
        app.info.cls = ManualGroup
    for info in app.registered_commands:
        if _default(info.cls, TyperCommand):
            info.cls = ManualCommand
    for group in app.registered_groups:
        if _default(group.cls, TyperGroup):
            group.cls = ManualGroup
        if group.typer_instance is not None:
            install(group.typer_instance)


def _default(cls: Any, base: type) -> bool:
    """Whether ``cls`` is typer's own default (unset, a placeholder, or ``base`` itself)."""
    from typer.models import DefaultPlaceholder

    return cls is None or cls is base or isinstance(cls, DefaultPlaceholder)
