"""Shipped examples: ``shapec examples`` lists and copies them, and their names work wherever a
command expects a file, from any folder."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from support import shapec

from shapec.shipped import example_files, examples_dir, find_example, resolve_file

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def elsewhere(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty current folder outside the repository."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_every_example_file_is_shipped_in_the_wheel() -> None:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    include = data["tool"]["hatch"]["build"]["targets"]["wheel"]["force-include"]
    assert include["examples"] == "shapec/examples"
    assert examples_dir().resolve() == (ROOT / "examples").resolve()
    names = {p.name for p in example_files()}
    assert {"cross.org", "lizard.org", "letter.txt", "my-sweep.toml",
            "random-32-32-10.map", "random-32-32-10-random-1.scen"} <= names  # fmt: skip


def test_names_resolve_with_or_without_suffix_and_never_with_a_folder(elsewhere: Path) -> None:
    assert find_example("cross") == examples_dir() / "cross.org"
    assert find_example("cross.org") == examples_dir() / "cross.org"
    assert find_example("letter", (".txt",)) == examples_dir() / "letter.txt"
    assert find_example("examples/cross.org") is None
    assert find_example("nope") is None
    (elsewhere / "cross.org").write_text("organism mine\nseed {}\n", encoding="utf-8")
    assert resolve_file(Path("cross.org")) == Path("cross.org")  # a file here wins


def test_a_folder_of_an_examples_name_does_not_hide_it(elsewhere: Path) -> None:
    (elsewhere / "gear").mkdir()  # e.g. a run folder named after the organism
    assert resolve_file(Path("gear"), (".org",)) == find_example("gear", (".org",))
    (elsewhere / "mine").mkdir()
    assert resolve_file(Path("mine"), (".org",)) == Path("mine")  # no example: the folder
    res = shapec("compile", "gear")
    assert res.returncode == 0, res.stderr


def test_list_names_kinds_modules_and_descriptions(elsewhere: Path) -> None:
    res = shapec("examples")
    assert res.returncode == 0, res.stderr
    lines = {ln.split()[0]: ln for ln in res.stdout.splitlines() if ln.strip()}
    assert "organism" in lines["cross.org"] and " 7 " in lines["cross.org"]
    assert "Cross: 7 modules" in lines["cross.org"]
    assert "1,148" in lines["gear.org"]
    assert "sweep spec" in lines["my-sweep.toml"]
    assert "MovingAI map" in lines["random-32-32-10.map"]


def test_copy_names_into_a_folder_and_keeps_existing_files(elsewhere: Path) -> None:
    res = shapec("examples", "copy", "cross", "letter.txt", "shapes")
    assert res.returncode == 0, res.stderr
    assert "created shapes/" in res.stdout
    assert sorted(p.name for p in (elsewhere / "shapes").iterdir()) == ["cross.org", "letter.txt"]
    (elsewhere / "shapes" / "cross.org").write_text("mine", encoding="utf-8")
    res = shapec("examples", "copy", "cross", "shapes")
    assert "kept 1" in res.stdout
    assert (elsewhere / "shapes" / "cross.org").read_text(encoding="utf-8") == "mine"


def test_copy_everything_into_examples_by_default(elsewhere: Path) -> None:
    assert shapec("examples", "copy").returncode == 0
    assert {p.name for p in (elsewhere / "examples").iterdir()} == {p.name for p in example_files()}


def test_copy_refuses_a_file_as_the_folder(elsewhere: Path) -> None:
    (elsewhere / "taken").write_text("x", encoding="utf-8")
    res = shapec("examples", "copy", "cross", "taken")
    assert res.returncode == 2
    assert "not a folder" in res.stderr


def test_copy_refuses_a_misspelt_name_instead_of_making_a_folder(elsewhere: Path) -> None:
    res = shapec("examples", "copy", "lizrd")
    assert res.returncode == 2
    assert "did you mean lizard?" in res.stderr
    assert not (elsewhere / "lizrd").exists()
    assert shapec("examples", "copy", "./lizrd").returncode == 0
    assert (elsewhere / "lizrd" / "lizard.org").is_file()


def test_example_names_work_where_files_are_expected(elsewhere: Path) -> None:
    assert "ok (7 modules)" in shapec("check", "cross", "lizard.org").stdout
    assert shapec("compile", "tshape").stdout.startswith("organism tshape")
    res = shapec("show", "snake", "-o", "pics/snake.png")
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "wrote pics/snake.png (6 modules; created pics/)"
    res = shapec("import", "letter", "-o", "letter.org")
    assert res.stdout.strip() == "wrote letter.org"
    assert shapec("check", "letter.org").returncode == 0
    res = shapec("plan", "--map", "random-32-32-10", "--scen", "random-32-32-10-random-1",
                 "-k", "5")  # fmt: skip
    assert res.returncode == 0, res.stderr
    res = shapec("sweep", "my-sweep", "--dry-run")
    assert res.returncode == 0, res.stderr
    assert "runs, 0 done" in res.stdout


def test_fmt_will_not_rewrite_a_shipped_example(elsewhere: Path) -> None:
    before = (examples_dir() / "lizard.org").read_text(encoding="utf-8")
    res = shapec("fmt", "-w", "lizard")
    assert res.returncode == 2
    assert "shapec examples copy lizard" in res.stderr
    assert (examples_dir() / "lizard.org").read_text(encoding="utf-8") == before


def test_presets_resolve_their_organisms_from_any_folder(elsewhere: Path) -> None:
    res = shapec("sweep", "--preset", "dam-starts", "--dry-run")
    assert res.returncode == 0, res.stderr
    assert "400 runs" in res.stdout
    listing = shapec("sweep", "--list").stdout
    assert "dam-faults" in listing and "issue" not in listing
