"""Property: every mutated example source compiles or fails with one located error line,
within 10 s and 1 GB; never a traceback. Seeded (derandomized) so CI runs the same cases;
``benchmarks/fuzz.py`` runs thousands of them."""

from __future__ import annotations

from fuzz_cases import BYTES, cases, check_case, peak_bytes
from hypothesis import HealthCheck, given, settings

BASELINE = peak_bytes()


@settings(
    max_examples=300,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(cases())
def test_mutated_examples_compile_or_fail_cleanly(case: tuple[str, bytes]) -> None:
    check_case(*case)
    assert peak_bytes() - BASELINE < BYTES
