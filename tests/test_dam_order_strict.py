"""--order and --strict are DAM options: the generic foreign-flag check refuses them for other
formers, sweeps apply ``order`` and refuse a ``strict`` sweep up front; each former gives its
own sweep columns through the registry."""

from __future__ import annotations

from pathlib import Path

import pytest
from support import NOTCH, shapec

from shapec.experiments import adapters
from shapec.experiments.checks import check_runs
from shapec.experiments.spec import expand
from shapec.experiments.spec_file import SpecError, parse_spec
from shapec.formers import registry
from shapec.formers.base import FormResult, Status, Verdict


def _spec(tmp_path: Path, options: str) -> list:
    (tmp_path / "notch.org").write_text(NOTCH)
    text = f"""
organisms = [{{ name = "notch" }}]
seeds = [0, 1]
[[algorithms]]
name = "dam"
options = {{ recruit = "sequential", timeout = 2, {options} }}
"""
    return list(expand(parse_spec(text, tmp_path / "sweep.toml")))


def test_order_and_strict_belong_to_the_dam_former() -> None:
    res = shapec("form", "examples/cross.org", "--algo", "astar", "--order", "formable")
    assert res.returncode == 2 and "--order: applies to --algo dam, not --algo astar" in res.stderr
    res = shapec("form", "examples/cross.org", "--algo", "dam", "--order", "sideways")
    assert res.returncode == 2 and "--order" in res.stderr and "formable" in res.stderr
    assert "Traceback" not in res.stderr


def test_a_strict_sweep_is_refused_before_any_run_with_the_reason(tmp_path: Path) -> None:
    runs = _spec(tmp_path, "strict = true")
    with pytest.raises(SpecError) as err:
        check_runs(runs)
    message = str(err.value)
    assert "notch.org:4:18: error: module 7 at (1, 1) cannot be reached" in message
    assert "nothing was run" in message
    # Re-ordered so that every module stays reachable, the same strict sweep is accepted.
    assert check_runs(_spec(tmp_path, 'strict = true, order = "formable"')) == 2


def test_a_sweep_applies_the_order(tmp_path: Path) -> None:
    written = adapters._prepare(_spec(tmp_path, 'order = "written"')[0])[1].organism
    formable = adapters._prepare(_spec(tmp_path, 'order = "formable"')[0])[1].organism
    assert sorted(written.cells()) == sorted(formable.cells())
    assert written.cells() != formable.cells()  # the notch's siblings come in another order


def test_each_former_gives_its_sweep_columns_through_the_registry(monkeypatch) -> None:
    for name in registry.names():
        assert callable(registry.sweep_row(name))
    result = FormResult("dam", Status.FORMED, "formed", "", Verdict(), {"valid": True}, None)
    monkeypatch.setattr(registry, "sweep_row", lambda name: lambda r: {"own": name})
    task = type("Task", (), {"organisms": ([1, 2, 3], [4, 5])})()
    row = adapters.row(result, task)  # type: ignore[arg-type]
    assert row["own"] == "dam" and row["modules"] == 5 and row["completed"] is True
