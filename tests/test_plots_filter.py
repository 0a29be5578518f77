"""Report figures of aided runs: errors with ±3σ envelopes, outages shaded, innovations."""

from __future__ import annotations

import matplotlib.pyplot as plt

import insloop
from insloop import plots


def test_filtered_runs_get_envelope_outage_and_innovation_figures():
    sc = insloop.load_scenario(
        "gnss-outage", {"duration_s": 40.0, "sensors": {"gnss": {"outages_s": [[10.0, 30.0]]}}}
    )
    res = insloop.run(sc)
    assert plots._outages(res) and abs(plots._outages(res)[0][0] * 60.0 - 10.0) < 0.5
    figs = plots.all_figures({"aided": res})
    captions = [c for c, _ in figs]
    assert "East position error and the filter's ±3σ" in captions
    assert "Normalised innovations" in captions
    # A free-SINS run gets none of them.
    free = insloop.run(insloop.load_scenario("thesis-tc", {"duration_s": 3.0}))
    free_figs = plots.all_figures({"free": free})
    assert not any("±3σ" in c for c, _ in free_figs)
    # The report closes what it embeds; here the test does.
    for _, f in figs + free_figs:
        plt.close(f)
