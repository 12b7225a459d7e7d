"""Sweeps and reports with several organisms per run (a group: ``cross+tshape`` or a list)."""

from __future__ import annotations

from pathlib import Path

import pytest
from support import shapec

from shapec.errors import ShapecError, SourceError
from shapec.experiments.group_report import entries, group_tables
from shapec.experiments.report import write_report
from shapec.experiments.spec import expand
from shapec.experiments.spec_file import parse_spec
from shapec.experiments.spec_flags import AxisFlags, apply_flags
from shapec.experiments.sweep import run_sweep
from shapec.experiments.table import read_rows
from shapec.experiments.worker import execute_run

GROUPS = """
name = "groups"
organisms = ["cross+tshape", ["snake", "cross"], "cross"]
seeds = 1
[[algorithms]]
name = "astar"
"""


def test_a_group_is_one_run_and_a_single_organism_keeps_its_key(tmp_path: Path) -> None:
    runs = expand(parse_spec(GROUPS, tmp_path / "g.toml"))
    assert [r.organism for r in runs] == ["cross+tshape", "snake+cross", "cross"]
    assert [len(r.also_paths) for r in runs] == [1, 1, 0]
    assert Path(runs[0].organism_path).name == "cross.org"
    assert Path(runs[0].also_paths[0]).name == "tshape.org"
    # a list and a "+" string name the same group: the same run
    again = parse_spec(GROUPS.replace('["snake", "cross"]', '"snake+cross"'), tmp_path / "g.toml")
    assert [r.key for r in expand(again)] == [r.key for r in runs]
    # a spec without groups names its runs as it did before groups existed
    alone = expand(parse_spec(GROUPS.replace('"cross+tshape", ["snake", "cross"], ', ""),
                              tmp_path / "g.toml"))  # fmt: skip
    assert alone[0].key == runs[2].key
    # sweep.json: a group's entry lists its files, a single organism's entry is as it was
    described = parse_spec(GROUPS, tmp_path / "g.toml").to_json()["organisms"]
    assert [Path(p).name for p in described[0]["group"]] == ["cross.org", "tshape.org"]
    assert set(described[2]) == {"label", "path", "modules"}


def test_an_unknown_member_is_named_at_its_place_in_the_spec(tmp_path: Path) -> None:
    text = 'name = "x"\norganisms = [\n  "tshape",\n  "cross+tshap+hshape",\n]\n' + (
        '[[algorithms]]\nname = "dam"\n'
    )
    with pytest.raises(SourceError) as info:
        parse_spec(text, tmp_path / "bad.toml")
    rendered = info.value.render()
    assert rendered.startswith(f"{tmp_path / 'bad.toml'}:4:10: error: organisms[1]: ")
    assert "organism 'tshap' of the group 'cross+tshap+hshape' not found" in rendered
    assert "^~~~~" in rendered
    listed = 'organisms = ["cross", ["snake", "lizzard"]]\n[[algorithms]]\nname = "dam"\n'
    with pytest.raises(SourceError, match=r"bad.toml:1:34: error: .*'lizzard'"):
        parse_spec(listed, tmp_path / "bad.toml")


@pytest.mark.parametrize(
    ("organisms", "message"),
    [
        ('[{ name = "cross+tshape", modules = 3 }]', "modules: cuts one organism, not a group"),
        ('[["cross"]]', "a group lists at least two organisms"),
        ('[["cross", 3]]', "a group's organisms are names or paths"),
    ],
)
def test_bad_groups_name_the_key(tmp_path: Path, organisms: str, message: str) -> None:
    text = f'organisms = {organisms}\n[[algorithms]]\nname = "dam"\n'
    with pytest.raises(ShapecError, match=message):
        parse_spec(text, tmp_path / "bad.toml")


def test_flags_give_a_group_and_its_seed_places(tmp_path: Path) -> None:
    flags = AxisFlags(organisms=["cross+tshape"], algos=["dam"],
                      placement={"seed_at": "20,20;35,20|15,25;32,25"})  # fmt: skip
    runs = expand(apply_flags(None, flags, tmp_path))
    assert [r.params()["seed_at"] for r in runs] == ["20,20;35,20", "15,25;32,25"]
    with pytest.raises(ShapecError, match="organism 'foo' of the group 'cross\\+foo' not found"):
        apply_flags(None, AxisFlags(organisms=["cross+foo"], algos=["dam"]), tmp_path)


def test_a_dam_group_row_holds_each_organism(tmp_path: Path) -> None:
    text = 'organisms = ["cross+tshape"]\n[[algorithms]]\nname = "dam"\n'
    (run,) = expand(parse_spec(text, tmp_path / "g.toml"))
    row = execute_run(run)
    assert row["status"] == "ok" and row["result"] == "formed" and row["completed"]
    assert row["modules"] == 13
    each = entries(row)
    assert [e["name"] for e in each] == ["cross", "tshape"]
    assert all(e["status"] == "formed" and e["time_formed_s"] > 0 for e in each)
    assert [e["modules_docked"] for e in each] == [7, 6]
    # the same seed places as shapec form's --seed-at, through the placement
    placed = parse_spec(text + '[[placements]]\nseed_at = "12,22;30,22"\n', tmp_path / "g.toml")
    (run,) = expand(placed)
    assert entries(execute_run(run))[1]["seed_cell"] == [18, 0]


def test_the_report_aggregates_groups_and_their_organisms(tmp_path: Path) -> None:
    spec = parse_spec(GROUPS, tmp_path / "g.toml")
    run_sweep(spec, tmp_path / "out", workers=0)
    rows = read_rows(tmp_path / "out" / "results.csv")
    assert {r["organism"]: len(entries(r)) for r in rows} == {
        "cross+tshape": 2, "snake+cross": 2, "cross": 0,
    }  # fmt: skip
    text = write_report(tmp_path / "out").read_text()
    assert "| group | former | formed | time last formed | modules docked |" in text
    assert "| cross+tshape | astar | 1 of 1 | 48 (48–48) steps | 13 (13–13) of 13 |" in text
    assert "| cross+tshape | astar | 2. tshape | 1 of 1 |" in text
    assert "| snake+cross | astar | 2. cross | 1 of 1 |" in text
    # a run that returned no entries (crashed) is a run in which no organism formed
    crashed = {**rows[0], "status": "crashed", "completed": False, "organisms": None}
    table = group_tables([rows[0], crashed])
    assert "| cross+tshape | astar | 1 of 2 |" in table
    assert "| cross+tshape | astar | 1. cross | 1 of 2 |" in table


def test_the_cli_refuses_bad_groups_with_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('organisms = [\n  "cross+tshap",\n]\n[[algorithms]]\nname = "dam"\n')
    result = shapec("sweep", bad, "--dry-run")
    assert result.returncode == 2
    assert f"{bad}:2:10: error: organisms[0]: organism 'tshap'" in result.stderr
    assert "Traceback" not in result.stderr
    # a group starts from no organism: --from is refused before anything runs
    result = shapec("sweep", "--organism", "cross+tshape", "--algo", "dam", "--from", "lizard",
                    "--dry-run")  # fmt: skip
    assert result.returncode == 2
    assert "--from: reconfigures one organism" in result.stderr
