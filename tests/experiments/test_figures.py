"""The learning-time figure's iteration panel: the mean over seeds covers only the iterations every run has,
so a run that finishes early does not make the mean jump (no training, no Ray)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from matplotlib.figure import Figure

from prpd_core.experiments import figures


def _run(successes: list[float], shift_at: int) -> SimpleNamespace:
    metrics = [{"iteration": i, "success": s, "stage": int(i >= shift_at), "alpha": 0.1,
                "event": "shift" if i == shift_at else "stay"} for i, s in enumerate(successes)]
    return SimpleNamespace(metrics=metrics)


def test_mean_stops_where_the_first_run_ends() -> None:
    short, long = _run([0.0, 0.5, 1.0], shift_at=1), _run([0.0, 0.1, 0.2, 0.0, 0.0, 0.0], shift_at=2)
    ax = Figure().subplots()
    figures._alpha_panel(ax, [short, long], "C0", "PRPD")
    bold = [line for line in ax.lines if line.get_label().startswith("PRPD: training success")]
    assert len(bold) == 1
    y = np.asarray(bold[0].get_ydata(), dtype=float)
    np.testing.assert_allclose(y[:3], [0.0, 0.3, 0.6])
    assert np.isnan(y[3:]).all()  # only the long run is left: no mean, its thin line alone
    thin = [line for line in ax.lines if line.get_linewidth() < 1 and line.get_linestyle() == "-"]
    assert len(thin) == 2 and len(thin[1].get_ydata()) == 6
    alpha = next(line for line in ax.lines if line.get_label().startswith("PRPD: α"))
    a = np.asarray(alpha.get_ydata(), dtype=float)
    assert np.isnan(a[:2]).all() and a[2] == 0.1 and np.isnan(a[3:]).all()  # both shifted by iteration 2
