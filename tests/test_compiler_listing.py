"""compile's reports: the stable JSON keys, slices that agree with dam.py, the text report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from shapec.compiler import dam
from shapec.compiler.listing import branch_slices, dumps, json_report, text_report
from shapec.compiler.load import compile_file, compile_text

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.org"))
SMALL = [p for p in EXAMPLES if p.stem not in {"gear"}]


def test_json_keys_are_stable() -> None:
    report = json_report(compile_file(EXAMPLES[0]))
    assert list(report) == ["name", "description", "modules", "dam", "goal_cluster", "formability"]
    assert list(report["formability"]) == ["formable", "problems", "parallel"]
    assert list(report["formability"]["parallel"]) == [
        "formable",
        "problems",
        "depth",
        "critical_path",
    ]
    assert list(report["modules"][0]) == ["id", "parent", "side", "cell", "heading"]
    assert list(report["dam"]) == [
        "plan",
        "edited_plans",
        "sequence",
        "symbols",
        "branches",
        "holds",
    ]


def test_cross_json_by_hand() -> None:
    report = json_report(compile_file(Path(EXAMPLES[0]).with_name("cross.org")))
    assert report["modules"][2] == {"id": 2, "parent": 0, "side": "R", "cell": [1, 0], "heading": 3}
    assert report["dam"]["plan"][:4] == [[0, "F"], [0, "R"], [0, "B"], [0, "L"]]
    assert report["dam"]["sequence"] == "F 0 R B 0 0 B B 0 0 L 0"
    assert report["dam"]["symbols"].split()[:3] == ["KFKF", "0000", "KRKF"]
    assert report["goal_cluster"][5] == [2, 0]


@pytest.mark.parametrize("path", SMALL, ids=lambda p: p.stem)
def test_slices_agree_with_the_list_lowerings(path: Path) -> None:
    org = compile_file(path)
    report = json_report(org)
    plan = [tuple(e) for e in report["dam"]["plan"]]
    edited = [[tuple(e) for e in plan[a:b]] for a, b in report["dam"]["edited_plans"]]
    # A module's edited plan: the entries whose recruiter is in its subtree (the thesis).
    by_definition = [[e for e in plan if e[0] in set(org.subtree(m.id))] for m in org.modules]
    assert edited == by_definition
    seq = report["dam"]["sequence"].split()
    branches = [[seq[a:b] for a, b in kids] for kids in report["dam"]["branches"]]
    assert branches == dam.module_branches(org)


def test_dumps_is_json() -> None:
    org = compile_file(EXAMPLES[0])
    assert json.loads(dumps(json_report(org))) == json_report(org)


def test_text_report_small() -> None:
    text = text_report(compile_file(Path(EXAMPLES[0]).with_name("cross.org")))
    assert "*0^" in text and "5<" in text
    assert "0:F 0:R 0:B 0:L 2:M 3:M" in text
    assert "F 0 R B 0 0 B B 0 0 L 0" in text
    assert "KFKF 0000 KRKF" in text
    assert "0: F 0 | R B 0 0 | B B 0 0 | L 0" in text
    assert "(2,0)" in text


def test_text_report_abbreviates_big_organisms() -> None:
    org = compile_text("organism big\nseed { R: chain 3000 { L: chain 200 } }\n")
    text = text_report(org)
    assert "too big to draw" in text and "more (see --format json)" in text
    assert len(text) < 40_000


def test_branch_slices_of_a_leaf_seed() -> None:
    assert branch_slices(compile_text("organism one seed { }")) == [[]]


def test_text_report_draws_wide_organisms_one_character_per_cell() -> None:
    gear = Path(EXAMPLES[0]).with_name("gear.org")
    picture = text_report(compile_file(gear)).split("plan (")[0]
    assert picture.count("@") == 1 and picture.count("#") == len(compile_file(gear)) - 1


def test_reports_of_a_lone_seed() -> None:
    org = compile_text("organism one\nseed { }\n")
    report = json_report(org)
    assert report["dam"]["sequence"] == "" and report["goal_cluster"] == [[0, 0]]
    assert "*0^" in text_report(org)
