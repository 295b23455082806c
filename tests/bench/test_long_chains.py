"""The long-chain section of benchmarks/run.py (figures reported, never asserted)."""

from __future__ import annotations

from armdyn.bench import Config, long_chain_figures, long_chain_markdown, long_chain_targets
from armdyn.bench.workload import TIMED


def test_long_chain_figures_and_table():
    """A 2-joint chain: build from an empty cache, every quantity per call, operation counts,
    one table row; the goals of the 12-, 20- and 30-joint arms it did not measure are
    "not measured", never missed."""
    chains = long_chain_figures((2,), Config.quick_mode(20))
    (chain,) = chains
    assert (chain["name"], chain["dof"]) == ("general_2dof", 2)
    assert chain["build"]["total_s"] > 0 and set(chain["per_call"]) == set(TIMED)
    assert set(chain["operations"]) >= {"M", "C", "g"}
    assert all(count > 0 for count in chain["operations"].values())
    table = long_chain_markdown(chains)
    assert "| 2 joints |" in table and "ddq vs `aba`" in table
    rows = long_chain_targets(chains)
    assert rows and {row["status"] for row in rows} == {"not measured"}
    assert {row["robot"] for row in rows} == {"general_12dof", "general_20dof", "general_30dof"}
