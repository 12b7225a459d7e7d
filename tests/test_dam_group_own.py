"""Each organism of a group recruits as it would alone and has its own time limit."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from shapec.compiler.ir import Organism
from shapec.formers.dam.config import DamConfig
from shapec.formers.dam.group import group_of
from shapec.formers.dam.harness import Harness, time_limit
from shapec.formers.dam.holds import recruit_holds


def _harness(orgs: list[Organism], cfg: DamConfig, seed: int = 0) -> Harness:
    group = group_of(orgs, cfg)
    return Harness(group.combined, cfg, seed, group=group)


def test_each_organism_recruits_its_own_way(example: Callable[[str], Organism]) -> None:
    # parallel above 6 modules: the cross (7) recruits in parallel, the tshape (6) with the
    # sequential token, each as it would alone; every module inherits its organism's way
    cfg = dataclasses.replace(DamConfig(), parallel_above=6)
    harness = _harness([example("cross"), example("tshape")], cfg)
    assert [c.recruit for c in harness.member_cfgs] == ["parallel", "sequential"]
    assert harness.member_holds[1] == {}
    result = harness.run()
    assert result.status == "formed"
    wiring = harness.links.organism
    ways = {(int(wiring[b.robot]), b.cfg.recruit) for b in harness.ctrl.modules.values()}
    assert ways == {(0, "parallel"), (1, "sequential")}
    assert [o["recruit"] for o in result.organisms] == ["parallel", "sequential"]


def test_each_organism_has_its_own_limit(example: Callable[[str], Organism]) -> None:
    cross, lizard = example("cross"), example("lizard")
    cfg = DamConfig()
    harness = _harness([cross, lizard], cfg)
    alone = [time_limit(o, c, recruit_holds(o, c))
             for o, c in zip((cross, lizard), harness.member_cfgs, strict=True)]  # fmt: skip
    assert harness.limits == alone
    assert harness.cfg.timeout == max(alone)


def test_an_organism_past_its_own_limit_timed_out_there(
    example: Callable[[str], Organism],
) -> None:
    harness = _harness([example("cross"), example("tshape")], DamConfig())
    harness.limits = [5.0, harness.limits[1]]  # the cross cannot form in 5 s
    result = harness.run()
    cross, tshape = result.organisms
    assert result.status == "timeout" and "cross" in result.reason
    assert cross["status"] == "timeout" and cross["time_formed_s"] is None
    assert cross["modules_docked"] < 7 and cross["time_limit_s"] == 5.0
    # the tshape, with its longer limit, went on and formed; then the run ended
    assert tshape["status"] == "formed" and tshape["time_formed_s"] is not None
    assert result.sim_time < harness.cfg.timeout
