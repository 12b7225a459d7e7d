"""``shapec examples``: list the shipped example files, or copy them out to edit them.

Every example name also works wherever a command expects a file (``shapec form cross``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer

from shapec.errors import OptionError

#: What each kind of file is.
KINDS: dict[str, str] = {
    ".org": "organism",
    ".txt": "bitmap",
    ".toml": "sweep spec",
    ".map": "MovingAI map",
    ".scen": "MovingAI scenario",
}


@dataclass(frozen=True)
class ExampleInfo:
    """One line of ``shapec examples``: name, kind, module count and what it is."""

    name: str
    kind: str
    modules: int | None
    description: str


def describe(path: Path) -> ExampleInfo:
    """Name, kind, modules (organisms and bitmaps) and a one-line description of an example."""
    text = path.read_text(encoding="utf-8")
    kind = KINDS.get(path.suffix, path.suffix)
    modules: int | None = None
    description = _first_comment(text)
    if path.suffix == ".org":
        description = _org_description(text) or description
        modules = _org_modules(text, path)
    elif path.suffix == ".txt":
        modules = sum(line.count("#") + line.count("@") for line in text.splitlines())
    elif path.suffix == ".toml":
        description = _toml_description(text) or description
    return ExampleInfo(path.name, kind, modules, description)


def _first_comment(text: str) -> str:
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("#") and stripped.strip("# "):
            return stripped.lstrip("#").strip()
    return ""


def _org_description(text: str) -> str:
    m = re.search(r'^\s*organism\s+\S+\s+"([^"]*)"', text, re.MULTILINE)
    return m.group(1) if m else ""


def _org_modules(text: str, path: Path) -> int | None:
    from shapec.compiler.load import compile_text
    from shapec.errors import ShapecError

    try:
        return len(compile_text(text, path).modules)
    except ShapecError:
        return None


def _toml_description(text: str) -> str:
    import tomllib

    try:
        value = tomllib.loads(text).get("description", "")
    except tomllib.TOMLDecodeError:
        return ""
    return value if isinstance(value, str) else ""


app = typer.Typer(
    invoke_without_command=True,
    no_args_is_help=False,
)


@app.callback()
def examples(ctx: typer.Context) -> None:
    """The shipped examples: list them (name, kind, modules, description), or copy them out.

    Any example name works where a file is expected, from any folder.

    Example: shapec examples   (then: shapec form cross --algo dam)
    """
    if ctx.invoked_subcommand is not None:
        return
    from shapec.shipped import example_files

    infos = [describe(p) for p in example_files()]
    width = max((len(i.name) for i in infos), default=4)
    kind_w = max((len(i.kind) for i in infos), default=4)
    typer.echo(f"{'name':<{width}}  {'kind':<{kind_w}}  {'modules':>7}  description")
    for i in infos:
        modules = f"{i.modules:,}" if i.modules is not None else "-"
        typer.echo(f"{i.name:<{width}}  {i.kind:<{kind_w}}  {modules:>7}  {i.description}")
    typer.echo("\ncopy them out with: shapec examples copy [NAME...] [DIR]")


@app.command("copy")
def copy(
    args: Annotated[
        list[str] | None,
        typer.Argument(
            metavar="[NAME...] [DIR]",
            help="Example names (all when none), then the folder to copy into "
            "(default: ./examples).",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Copy shipped examples into a folder; files already there are kept, never overwritten.

    Example: shapec examples copy cross lizard.org my-shapes
    """
    from shapec.shipped import example_files, find_example

    words = list(args or [])
    dest = Path("examples")
    if words and find_example(words[-1]) is None:
        _refuse_typo(words[-1])
        dest = Path(words.pop())
    unknown = [w for w in words if find_example(w) is None]
    if unknown:
        known = ", ".join(p.name for p in example_files())
        raise OptionError("NAME", f"no example called {unknown[0]!r} (known: {known})")
    if dest.exists() and not dest.is_dir():
        raise OptionError("DIR", f"{dest} exists and is not a folder")
    paths = [p for w in words if (p := find_example(w)) is not None] or example_files()
    from shapec.shipped import copy_examples

    created = not dest.exists()
    written = copy_examples(paths, dest)
    kept = len(paths) - len(written)
    note = f" (created {dest}/)" if created else ""
    typer.echo(f"copied {len(written)} example(s) to {dest}/{note}")
    if kept:
        typer.echo(f"kept {kept} file(s) already there (delete them to copy again)")


def _refuse_typo(word: str) -> None:
    """A last word that is not an example is the folder, unless it looks like a misspelt name.

    ``shapec examples copy crosss`` would otherwise copy every example into a new ``crosss/``.
    A path that exists, or one written with a folder part (``./crosss``), is always the folder.
    """
    import difflib

    from shapec.shipped import example_files

    if Path(word).exists() or Path(word).name != word:
        return
    names = [p.name for p in example_files()]
    stems = [p.stem for p in example_files()]
    close = difflib.get_close_matches(word, [*stems, *names], n=1, cutoff=0.85)
    if close:
        raise OptionError(
            "NAME",
            f"no example called {word!r} (did you mean {close[0]}?); to copy every example into "
            f"a new folder, write it as ./{word}",
        )


def register(root: typer.Typer) -> None:
    root.add_typer(app, name="examples")
