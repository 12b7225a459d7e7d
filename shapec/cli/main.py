"""The ``shapec`` typer app: registers each command module and maps ShapecError to exit codes."""

from __future__ import annotations

import importlib
import sys
from typing import Annotated

import typer

from shapec import __version__
from shapec.errors import ShapecError

#: Command modules under shapec.cli; each exposes ``register(app)``.
COMMAND_MODULES: tuple[str, ...] = (
    "form",
    "show",
    "sweep",
    "report",
    "compile",
    "check",
    "replay",
    "render",
    "fmt",
    "import_",
    "plan",
    "examples",
)

app = typer.Typer(
    name="shapec",
    help="Compile organism shapes and form them from a swarm (DAM or A*), recorded for replay.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"shapec {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """shapec: organism DSL compiler and formation planners."""


for _name in COMMAND_MODULES:
    importlib.import_module(f"shapec.cli.{_name}").register(app)


def run() -> None:
    """Console entry point: domain errors become a message and an exit code, no traceback.

    typer's standalone mode already turns usage errors into a message and exit code 2.
    """
    try:
        app()
    except ShapecError as err:
        print(err.render(), file=sys.stderr)
        sys.exit(err.exit_code)
