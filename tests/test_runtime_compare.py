"""The filter comparison: the certified filter keeps every hypothesis, the peers do not."""

from __future__ import annotations

import numpy as np
import pytest

from vimcert.runtime.compare import compare_filters, comparison_figure, run_metrics
from vimcert.runtime.sampled import SampledRun


@pytest.fixture(scope="module")
def comparison():
    return compare_filters(horizons={"fig3": 2.0, "ur5": 0.05}, certify=False)


def test_only_the_certified_filter_keeps_every_hypothesis(comparison) -> None:
    fig3 = comparison.metrics["fig3"]
    assert fig3["safe"]["K_hypotheses_share"] == 1.0
    assert fig3["none"]["K_hypotheses_share"] < 0.5  # rule (26) makes K non-symmetric
    assert fig3["tank"]["envelope_share"] < 1.0  # the tank lets K leave the envelope
    assert comparison.metrics["ur5"]["safe"]["K_hypotheses_share"] == 1.0
    for task in comparison.metrics.values():
        for m in task.values():
            assert m["completed"] and 0.0 <= m["delivered_share"] <= 1.0


def test_the_metrics_see_a_broken_schedule(comparison) -> None:
    run = comparison.runs["fig3"]["safe"]
    K = run.K.copy()
    K[5:] *= 3.0  # a jump above K_hi
    broken = SampledRun(**{**run.__dict__, "K": K})
    g = comparison.gains["fig3"]
    n = K.shape[1]
    m = run_metrics(broken, g, np.full(n, 100.0), np.full(n, -10.0), np.full(n, 10.0))
    assert m["envelope_share"] < 1.0 and m["rate_share"] < 1.0


def test_plots_have_labelled_axes(comparison) -> None:
    import matplotlib.pyplot as plt

    for task in ("fig3", "ur5"):
        fig = comparison_figure(comparison, task)
        assert all(a.get_ylabel() for a in fig.axes)
        assert all(a.get_xlabel() == "t [s]" for a in fig.axes[2:])
        plt.close(fig)
