"""Property-based fuzzing of every file loader (issue 15), a few hundred inputs each, derandomized.

Each loader must return a value or raise its own error type with a one-line message, within a second
and 1 GiB (`loader_fuzz.check`). Seeds are the real files in ../shared. The 10,000-input campaign is
benchmarks/fuzz_loaders.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from loader_fuzz import LoaderCase, baseline_rss, cases, check, strategy, warm_up

EXAMPLES_PER_LOADER = 250
CASES = {case.name: case for case in cases()}


@pytest.mark.parametrize("name", sorted(CASES))
def test_loader_keeps_its_contract(name: str, tmp_path: Path, genomes_dir: Path) -> None:
    case: LoaderCase = CASES[name]
    seeds = case.seeds(genomes_dir.parent, tmp_path)  # ../shared (the fixture fails loudly if missing)
    assert seeds and all(seeds)
    target = tmp_path / f"input{case.suffix}"
    warm_up(case, target, seeds)  # the real files load (or are refused) within the contract
    rss = baseline_rss()
    outcomes: dict[str, int] = {}

    @settings(
        max_examples=EXAMPLES_PER_LOADER,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(data=strategy(case, seeds))
    def run(data: bytes) -> None:
        result = check(case, target, data, rss)
        outcomes[result] = outcomes.get(result, 0) + 1

    run()
    assert sum(outcomes.values()) >= EXAMPLES_PER_LOADER
    assert outcomes.get("refused", 0) > 0  # the inputs do reach the loader's checks
