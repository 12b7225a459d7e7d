"""The ``shapec`` typer app: registers each command module and maps ShapecError to exit codes."""

from __future__ import annotations

import importlib
import signal
import sys
from pathlib import Path
from typing import Annotated

import typer

from shapec import __version__
from shapec.cli.manual import install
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
    "runs",
)

HELP = "\n\n".join((
    "Compile organism shapes and form them from a swarm (DAM or A*), recorded for replay.",
    "Every command has --help with an example. Example names (shapec examples) work "
    "wherever a file is expected, from any folder.",
    "Examples:",
    "  shapec examples",
    "  shapec form cross --algo dam --seed 1",
    "  shapec render runs/cross-dam-s1/cross.rrd -o cross.gif",
    "  shapec sweep --list",
    "  shapec runs clean --dry-run",
))

app = typer.Typer(
    name="shapec",
    help=HELP,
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
install(app)  # plain metavars in every help text (shapec.cli.manual)


def _terminated(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def run() -> None:
    """Console entry point: domain errors become a message and an exit code, no traceback.

    typer's standalone mode already turns usage errors into a message and exit code 2.
    SIGTERM ends the command like Ctrl-C does, through every ``finally`` (temporary files
    removed, nothing half-written left under a final name).
    """
    signal.signal(signal.SIGTERM, _terminated)
    try:
        app()
    except ShapecError as err:
        _example_hint(err)
        print(err.render(), file=sys.stderr)
        sys.exit(err.exit_code)


def _example_hint(err: ShapecError) -> None:
    """``examples/cross.org`` typed outside the repository: name the shipped example instead."""
    from shapec.errors import SourceError

    if not isinstance(err, SourceError) or "no such file" not in err.message:
        return
    from shapec.shipped import find_example

    found = find_example(Path(err.path).name)
    if found is not None:
        err.message += (f" (a shipped example is called {found.stem!r}: give just {found.stem},"
                        f" or copy it here: shapec examples copy {found.stem} .)")  # fmt: skip
