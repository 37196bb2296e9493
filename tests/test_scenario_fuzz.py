"""Property-based fuzz of the scenario schema through the command line (issue 13).

Mutated bundled scenarios (:mod:`scenario_fuzz`: wrong types, extreme and non-finite
numbers, numbers scaled by powers of ten, missing and unknown keys, deep and huge values,
odd strings, keys and expressions) go through ``syncpath check`` and ``syncpath run
--t-final 2`` in this process. Every one must keep the contract: exit 0 or 2 (``run``: or
1 for a valid input whose run failed, with trajectory.csv written), at most one
``error:`` line, which every failure has, and no traceback, even from compiled code.

Hypothesis is derandomized (the same cases on every run), without shrinking or database.
CI runs a bounded number of cases; ``python tests/scenario_fuzz.py 2000 200`` runs the
acceptance counts of issue 13 and prints the figures.
"""

from __future__ import annotations

import json

from scenario_fuzz import fuzz

#: Cases per CI run (the suite's time budget); the acceptance run uses 2000 and 200.
N_CHECK = 200
N_RUN = 10


def test_mutated_scenarios_keep_the_cli_contract(tmp_path):
    report = fuzz(N_CHECK, N_RUN, tmp_path)
    assert report["check"]["cases"] == N_CHECK and report["run"]["cases"] == N_RUN
    problems = report["check"]["problems"] + report["run"]["problems"]
    assert not problems, json.dumps(problems[:5], indent=1)
    # the generator reaches both outcomes: accepted files and refused ones
    assert report["check"]["exit"].get(0, 0) > 0 and report["check"]["exit"].get(2, 0) > 0
