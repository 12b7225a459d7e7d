"""The time-out report's stalled sides: modules that only pass a block on (their parent not
docked, or held for undocked modules) come down to the few sides stalled for a reason of
their own, and the summary names those with how many modules each keeps out."""

from __future__ import annotations

from shapec.formers.dam.blocked import Undocked, roots, summary


def row(module: int, cause: str, *blockers: int) -> Undocked:
    return Undocked(module, (module, 0), cause, tuple(blockers))


def test_a_cut_off_subtree_and_the_sides_held_on_it_share_one_root() -> None:
    rows = [
        row(1, "approach failures"),
        row(2, "parent not docked", 1),
        row(3, "parent not docked", 2),
        row(4, "held", 3),  # a lane hold on a module of the cut-off subtree
        row(5, "parent not docked", 4),
        row(6, "no recruit answered"),
        row(7, "held", 0),  # waits for a docked module only: the hold itself is stuck
    ]
    got = roots(rows)
    assert got == {1: 1, 2: 1, 3: 1, 4: 1, 5: 1, 6: 6, 7: 7}
    text = summary(rows)
    assert text.startswith("7 never docked: 3 parent not docked, 2 held, 1 no recruit answered")
    assert text.endswith("; 3 stalled sides: module 1 (approach failures) keeps 5 out, "
                         "module 6 (no recruit answered) keeps 1 out, module 7 (held) keeps 1 out")


def test_holds_waiting_in_a_cycle_end_at_one_of_them() -> None:
    rows = [row(1, "held", 2), row(2, "held", 1), row(3, "parent not docked", 2)]
    got = roots(rows)
    assert len(set(got.values())) == 1 and set(got) == {1, 2, 3}


def test_no_stalled_sides_named_when_every_module_stands_on_its_own() -> None:
    rows = [row(1, "recruit approaching"), row(2, "closed in", 0)]
    assert summary(rows) == "2 never docked: 1 closed in, 1 recruit approaching"
