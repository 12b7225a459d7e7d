"""Several organisms and self-repair, seen: the recording's views, series and marks, the render's
close-ups, the statistics files' columns and A*'s organism lines (hand-made traces, small runs)."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from record_support import FLOCKING, IN_ORGANISM, read, run_info, sim_trace
from rerun.chunk import RrdReader
from support import shapec

from shapec.record import occupancy, paths, record_run
from shapec.record.reader import read_playback
from shapec.record.render import FrameDrawer, render_png
from shapec.trace import Event, Part, SimTrace


def group_trace() -> SimTrace:
    """Two organisms of two cells each, far apart; robots 0 and 1 are their seeds, robot 2
    docks on organism a's second cell at 3 s, robot 3 on b's at 5 s."""
    trace = sim_trace(steps=40, robots=4)
    poses = trace.poses
    poses[:, 0, :2] = [4.0, 5.0]
    poses[:, 1, :2] = [14.0, 5.0]
    poses[:, 2, :2] = np.linspace([8.0, 12.0], [4.0, 6.0], 40)
    poses[15:, 2, :2] = [4.0, 6.0]
    poses[:, 3, :2] = np.linspace([10.0, 12.0], [15.0, 5.0], 40)
    poses[25:, 3, :2] = [15.0, 5.0]
    states = np.full((40, 4), FLOCKING)
    states[:, :2] = IN_ORGANISM
    states[15:, 2] = IN_ORGANISM
    states[25:, 3] = IN_ORGANISM
    cells = [(4.0, 5.0), (4.0, 6.0), (14.0, 5.0), (15.0, 5.0)]
    return dataclasses.replace(
        trace, poses=poses, states=states, goal_cells=cells,
        goal_headings=[0.0] * 4, recruit_target=None, approach_paths=[],
        events=[Event(3.0, "docked", "robot 2 docked as module 1", robot=0, organism=0),
                Event(5.0, "docked", "robot 3 docked as module 1", robot=1, organism=1)],
        series={"modules_docked": states.__ge__(IN_ORGANISM).sum(axis=1).astype(float)},
        organisms=[Part("a", 0, 2), Part("b", 2, 4)],
    )


def drop_trace() -> SimTrace:
    """One organism of three cells; robot 2 (on the third) drops at 2 s and drives off, robot
    3 fills its cell at 5 s."""
    trace = sim_trace(steps=40, robots=4)
    poses = trace.poses
    poses[:, 0, :2] = [4.0, 5.0]
    poses[:, 1, :2] = [4.0, 6.0]
    poses[:, 2, :2] = [4.0, 7.0]
    poses[10:, 2, :2] = np.linspace([5.0, 8.0], [12.0, 12.0], 30)
    poses[:, 3, :2] = np.linspace([10.0, 2.0], [4.0, 7.0], 40)
    poses[25:, 3, :2] = [4.0, 7.0]
    states = np.full((40, 4), FLOCKING)
    states[:, :3] = IN_ORGANISM
    states[10:, 2] = FLOCKING
    states[25:, 3] = IN_ORGANISM
    return dataclasses.replace(
        trace, poses=poses, states=states, goal_cells=[(4.0, 5.0), (4.0, 6.0), (4.0, 7.0)],
        goal_headings=[0.0] * 3, recruit_target=None, approach_paths=[],
        events=[Event(2.0, "dropped", "module 2 lost its docking units", robot=2, level="WARN"),
                Event(5.0, "repaired", "cell (0, 2) filled after 3.0 s", robot=0)],
        series={"modules_docked": states.__ge__(IN_ORGANISM).sum(axis=1).astype(float)},
    )


@pytest.fixture(scope="module")
def group_rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return record_run(group_trace(), run_info(), tmp_path_factory.mktemp("g") / "group.rrd")


@pytest.fixture(scope="module")
def drop_rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return record_run(drop_trace(), run_info(), tmp_path_factory.mktemp("d") / "drop.rrd")


def views(rrd: Path) -> dict[str, tuple[str, dict | None]]:
    """The blueprint's views by name: (kind, visual bounds or None)."""
    reader = RrdReader(rrd)
    (blueprint,) = reader.blueprints()
    names: dict[str, tuple[str, str]] = {}
    bounds: dict[str, dict] = {}
    for chunk in reader.stream(store=blueprint).to_chunks():
        row = chunk.to_record_batch().to_pylist()[0]
        if "ViewBlueprint:display_name" in row:
            names[chunk.entity_path] = (row["ViewBlueprint:display_name"][0],
                                        row["ViewBlueprint:class_identifier"][0])  # fmt: skip
        if chunk.entity_path.endswith("/VisualBounds2D"):
            bounds[chunk.entity_path.rsplit("/", 1)[0]] = row["VisualBounds2D:range"][0]
    return {name: (kind, bounds.get(view)) for view, (name, kind) in names.items()}


#: rerun's container kind of a ``Tabs`` container, as the blueprint store holds it.
TABS = 1


def containers(rrd: Path) -> list[int]:
    """The kinds of the blueprint's containers."""
    reader = RrdReader(rrd)
    (blueprint,) = reader.blueprints()
    return [row["ContainerBlueprint:container_kind"][0]
            for chunk in reader.stream(store=blueprint).to_chunks()
            for row in chunk.to_record_batch().to_pylist()
            if "ContainerBlueprint:container_kind" in row]  # fmt: skip


def test_a_close_up_view_per_organism_framed_on_its_goal_cells(group_rrd: Path) -> None:
    shown = views(group_rrd)
    assert "Organism (goal close-up)" not in shown
    for name, (x, y) in (("a", (4.0, 5.5)), ("b", (14.5, 5.0))):
        kind, box = shown[name]
        assert kind == "2D" and box is not None
        assert box["x_range"][0] < x < box["x_range"][1]
        assert box["y_range"][0] < -y < box["y_range"][1]  # the view sees y flipped
        assert box["x_range"][1] - box["x_range"][0] < 10  # a close-up, not the arena
    other = shown["b"][1]["x_range"]
    assert not other[0] < 4.0 < other[1]  # b's view does not show a


def test_one_organism_keeps_one_close_up(tmp_path: Path) -> None:
    rrd = record_run(sim_trace(), run_info(), tmp_path / "one.rrd")
    names = set(views(rrd))
    assert "Organism (goal close-up)" in names and "a" not in names
    assert f"/{paths.ORGANISMS}" not in read(rrd).entities


def test_each_organism_has_a_frame_a_docked_series_and_named_events(group_rrd: Path) -> None:
    rec = read(group_rrd)
    assert rec.static_value(f"/{paths.ORGANISMS}", "LineStrips2D:labels") == ["a", "b"]
    for k, final in ((0, 2.0), (1, 2.0)):
        values = rec.column(f"/{paths.organism_docked(k)}", "Scalars:scalars")
        assert values[0] == [1.0] and values[-1] == [final]
    texts = [t[0] for t in rec.column(f"/{paths.EVENTS}", "TextLog:text")]
    assert texts[0] == "docked [a, robot 0]: robot 2 docked as module 1"
    assert texts[1].startswith("docked [b, robot 1]")


def test_render_draws_a_close_up_per_organism(group_rrd: Path) -> None:
    run = read_playback(group_rrd)
    assert [o.name for o in run.organisms] == ["a", "b"]
    assert run.module_ids() == [0, 1, 0, 1]
    drawer = FrameDrawer(run)
    try:
        image = drawer.frame(7.0)
        assert [c[4] for c in drawer.close_ups] == ["a", "b"]
        titles = [c[1].get_text() for c in drawer.close_ups]
        assert titles == ["a: 2 of 2 docked", "b: 2 of 2 docked"]
        assert image.shape == (720, 1280, 3)
    finally:
        drawer.close_figure()


def test_vacancies_are_the_cells_emptied_after_being_held() -> None:
    held = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 1], [1, 0], [1, 0]], dtype=bool)
    found = occupancy.vacancies(held, np.arange(7.0))
    assert found == [occupancy.Vacancy(0, 3.0, 5.0), occupancy.Vacancy(1, 5.0, None)]


def test_a_repair_is_marked_in_the_recording_and_read_back(drop_rrd: Path) -> None:
    ent = read(drop_rrd).entities
    for entity in (paths.VACANCIES, paths.REFILLED, paths.DROPPED):
        assert f"/{entity}" in ent
    run = read_playback(drop_rrd)
    assert run.vacancies is not None and run.refilled is not None and run.dropped is not None
    assert run.vacancies.at(1.0)[0] == []
    assert len(run.vacancies.at(3.0)[0]) == 3  # the vacant cell's square and X
    assert run.vacancies.at(6.0)[0] == [] and run.refilled.at(3.0)[0] == []
    (disc,) = run.refilled.at(6.0)[0]
    assert np.allclose(disc.reshape(2), [4.0, 7.0])
    rings, names = run.dropped.at(6.0)
    assert names == ["2 dropped"] and np.allclose(rings[0].mean(axis=0), run.xy[30, 2], atol=0.1)
    assert render_png(run, 3.0)[:8] == b"\x89PNG\r\n\x1a\n"


def test_dam_statistics_files_name_each_robots_organism(tmp_path: Path) -> None:
    res = shapec("form", "cross", "tshape", "--algo", "dam", "--seed", "0", "--no-record",
                 "--out", tmp_path, "--json")  # fmt: skip
    assert res.returncode == 0, res.stderr
    folder = Path(json.loads(res.stdout)["out_dir"])
    robots = list(csv.DictReader((folder / "robots.csv").open()))
    seeds = {r["organism"]: r["organism_module_id"] for r in robots if r["id"] in ("0", "1")}
    assert seeds == {"cross": "0", "tshape": "0"}
    docked = [r for r in robots if r["organism"]]
    assert len(docked) == 13 and {r["organism"] for r in docked} == {"cross", "tshape"}
    organisms = list(csv.DictReader((folder / "organisms.csv").open()))
    assert [o["name"] for o in organisms] == ["cross", "tshape"]
    events = list(csv.DictReader((folder / "events.csv").open()))
    assert all(e["organism"] in ("cross", "tshape") for e in events if e["kind"] == "docked")


def test_dam_statistics_files_carry_the_repairs(tmp_path: Path) -> None:
    res = shapec("form", "tshape", "--algo", "dam", "--fault", "drop=1", "--seed", "0",
                 "--no-record", "--out", tmp_path, "--json")  # fmt: skip
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    folder = Path(summary["out_dir"])
    organism = json.loads((folder / "organism.json").read_text())
    assert organism["repairs"] == summary["repairs"] == 1
    assert organism["repair_time_s"] == summary["repair_time_s"]
    assert organism["dropped_modules"] == len(summary["fault_counts"]["dropped_modules"]) == 1
    robots = list(csv.DictReader((folder / "robots.csv").open()))
    assert len([r for r in robots if r["dropped_at_s"]]) == 1
    kinds = [e["kind"] for e in csv.DictReader((folder / "events.csv").open())]
    assert kinds.count("dropped") == 1 and kinds.count("repaired") == summary["repairs"]


def test_astar_text_and_robots_csv_list_the_organisms(tmp_path: Path) -> None:
    res = shapec("form", "cross", "tshape", "--algo", "astar", "--no-record", "--out", tmp_path)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    at = lines.index("organisms:")
    assert lines[at + 1].startswith("  cross: formed from step ")
    assert lines[at + 1].endswith("7 of 7 modules on their goal cells")
    assert lines[at + 2].startswith("  tshape: formed")
    folder = next(tmp_path.glob("cross-tshape-astar-*"))
    robots = list(csv.DictReader((folder / "robots.csv").open()))
    assert sorted(r["organism"] for r in robots) == ["cross"] * 7 + ["tshape"] * 6


def test_five_organisms_get_a_tab_each_and_two_rows_of_close_ups(tmp_path: Path) -> None:
    trace = sim_trace(steps=10, robots=5)
    cells = [(3.0 + 3 * k, 10.0) for k in range(5)]
    trace = dataclasses.replace(trace, goal_cells=cells, goal_headings=[0.0] * 5,
                                organisms=[Part(f"o{k}", k, k + 1) for k in range(5)])  # fmt: skip
    rrd = record_run(trace, run_info(), tmp_path / "five.rrd")
    one = record_run(sim_trace(steps=10, robots=5), run_info(), tmp_path / "one.rrd")
    assert {f"o{k}" for k in range(5)} <= set(views(rrd))
    assert containers(rrd).count(TABS) == containers(one).count(TABS) + 1  # the close-ups
    drawer = FrameDrawer(read_playback(rrd))
    try:
        drawer.frame(1.0)
        rows = {round(c[0].ax.get_position().y0, 2) for c in drawer.close_ups}
        assert len(drawer.close_ups) == 5 and len(rows) == 2
    finally:
        drawer.close_figure()
