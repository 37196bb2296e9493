"""Every bundled one-edge scenario gives the summary it gave before teams and networks.

``tests/data/golden_v0.json`` holds the summaries of the bundled scenarios computed by the
two-agent simulator that preceded the graph laws (which stopped the integrator at every
output instant). With ``[simulation] interpolate = false`` the current simulator takes the
same steps, so every number must agree to 1e-12 (the issue's bound; the observed worst is
1e-14, rounding in reordered sums). With the default dense output the integrator takes
longer steps and the outputs are interpolated: the numbers then agree to the integration
accuracy (rtol 1e-10): distances and errors to 1e-9, settling times (crossings of a
threshold located on the output grid) to 1e-6 s.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import syncpath

GOLDEN = json.loads((Path(__file__).parent / "data" / "golden_v0.json").read_text())


def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _compare(name, interpolate):
    data = syncpath.load_scenario(name).model_dump(exclude_unset=True, by_alias=True)
    data.setdefault("simulation", {})["interpolate"] = interpolate
    got = _flat(syncpath.simulate(data).summary)
    worst = {}
    for key, want in _flat(GOLDEN[name]["summary"]).items():
        assert key in got, key
        have = got[key]
        if isinstance(want, bool) or not isinstance(want, int | float) or want is None:
            assert have == want, key
        else:
            worst[key] = abs(have - want)
    return worst


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_bundled_summary_equals_golden_without_interpolation(name):
    worst = _compare(name, interpolate=False)
    bad = {k: d for k, d in worst.items() if d > 1e-12}
    assert not bad, bad


def test_default_with_dense_output_agrees_to_integration_accuracy():
    worst = _compare("default", interpolate=True)
    for key, d in worst.items():
        limit = 1e-6 if key.endswith("settling_time") else 1e-9
        assert d <= limit, (key, d)
