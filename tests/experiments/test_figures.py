"""The report figures without training or Ray: the learning-time figure's iteration panel (the mean over seeds
covers only the iterations every run has, so a run that finishes early does not make the mean jump), the drop
figure's bars, and error bars clipped to their quantity's range."""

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


def test_drop_figure_has_a_bar_pair_per_evaluation_and_the_papers_pair_hatched() -> None:
    from prpd_core.experiments.drop import DropSpec
    from prpd_core.experiments.spec import Evaluation

    plain, pybullet = Evaluation(resolution=30.0, episodes=100), Evaluation(resolution=30.0, backend="pybullet")
    groups = [SimpleNamespace(name="dr", label="with DR"), SimpleNamespace(name="nodr", label="w/o DR")]
    spec = SimpleNamespace(groups=groups, evaluations=[plain, pybullet], drop=DropSpec("dr", "nodr", (0.881, 0.517)))

    def result(group: str, rates: dict) -> SimpleNamespace:
        evals = {ev: {"success_rate": r} for ev, r in rates.items()}
        return SimpleNamespace(job=SimpleNamespace(group=group), evals=evals)

    results = [result("dr", {plain: 0.9, pybullet: 0.8}), result("dr", {plain: 1.0}), result("nodr", {plain: 0.6})]
    ax = Figure().subplots()
    figures.drop(spec, results, lambda name: ax)
    bars = [(round(p.get_x() + p.get_width() / 2, 2), round(p.get_height(), 3), p.get_hatch()) for p in ax.patches]
    # with DR left of each tick (plain: mean of 0.9 and 1.0), w/o DR right; the paper's pair hatched at tick 2
    assert bars == [(-0.2, 0.95, None), (0.8, 0.8, None), (1.8, 0.881, "//"), (0.2, 0.6, None), (2.2, 0.517, "//")]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["paper DR", "paper DR\npybullet", "the paper\n(hatched)"]


def test_error_bars_stay_inside_their_range() -> None:
    # a time of 0.5 ± 0.8 h may not reach below 0 h, a success of 0.95 ± 0.1 not above 1
    np.testing.assert_allclose(figures._bar(0.5, 0.8), [[0.5], [0.8]])
    np.testing.assert_allclose(figures._bar([0.95, 0.5], [0.1, 0.1], high=1.0), [[0.1, 0.1], [0.05, 0.1]])


def test_rung_samples_marks_each_run_so_a_lone_run_shows_in_its_colour() -> None:
    ladder = SimpleNamespace(schedule=SimpleNamespace(resolutions=lambda: [70.0, 30.0]))
    groups = [SimpleNamespace(name=n, label=n, configs={0: ladder}) for n in ("a", "b")]

    def result(group: str, reach: dict[float, float]) -> SimpleNamespace:
        metrics = [{"resolution": d, "samples": s * 1e6, "wall_s": 360.0, "event": "shift" if d == 70 else "done"}
                   for d, s in reach.items()]
        return SimpleNamespace(job=SimpleNamespace(group=group), metrics=metrics)

    results = [result("a", {70.0: 1.0, 30.0: 2.0}), result("a", {70.0: 1.5}), result("b", {70.0: 0.5})]
    ax = Figure().subplots()
    figures.rung_samples(SimpleNamespace(groups=groups), results, lambda name: ax)
    marks = sorted((line.get_color(), tuple(np.round(line.get_xdata(), 1)), tuple(line.get_ydata()))
                   for line in ax.lines if line.get_marker() == "D")
    # group a left of each tick (two runs at Δ70, one at Δ30), b right of Δ70; no box line stands in for a run
    assert marks == [("C0", (-0.2, -0.2), (1.0, 1.5)), ("C0", (0.8,), (2.0,)), ("C1", (0.2,), (0.5,))]


def test_rung_samples_draws_a_run_short_of_its_rung_as_a_hollow_triangle_outside_the_box() -> None:
    ladder = SimpleNamespace(schedule=SimpleNamespace(resolutions=lambda: [70.0, 30.0]))
    groups = [SimpleNamespace(name="a", label="a", configs={0: ladder})]
    reached = [{"resolution": 70.0, "samples": 1e6, "wall_s": 360.0, "event": "shift"},
               {"resolution": 30.0, "samples": 2e6, "wall_s": 720.0, "event": "done"}]
    stopped = [{"resolution": 70.0, "samples": 1.5e6, "wall_s": 360.0, "event": "shift"},
               {"resolution": 30.0, "samples": 8e6, "wall_s": 7200.0, "event": "stay"}]  # its budget at Δ30
    results = [SimpleNamespace(job=SimpleNamespace(group="a"), metrics=m) for m in (reached, stopped, [])]
    ax = Figure().subplots()
    figures.rung_samples(SimpleNamespace(groups=groups), results, lambda name: ax)
    open_marks = [(tuple(line.get_xdata()), tuple(line.get_ydata())) for line in ax.lines if line.get_marker() == "^"]
    assert open_marks == [((1.0,), (8.0,))]  # at Δ30, the stopped run's 8 M samples; the run not started: none
    box_runs = [tuple(line.get_ydata()) for line in ax.lines if line.get_marker() == "D"]
    assert box_runs == [(1.0, 1.5), (2.0,)]  # the Δ30 box holds the run that reached it, and only that one
    assert "short of the rung's target" in ax.get_legend().get_texts()[-1].get_text()
    legend, axes = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert legend.y1 < axes.y0  # below the axes, so it covers no run's point
    twin = next(a for a in ax.figure.axes if a is not ax)
    dashed = next(line for line in twin.lines if line.get_linestyle() == "--")
    assert tuple(dashed.get_ydata()) == (0.1, 0.2)  # Δ70: both started runs; Δ30: the one that reached it
    assert [(t.get_text(), t.xy) for t in twin.texts] == [("n=1", (1.0, 0.2))]  # so the drop says it is one run


def test_sweep_marks_each_finished_run_and_leaves_a_stopped_one_hollow() -> None:
    def group(name: str, c4: float) -> SimpleNamespace:
        config = SimpleNamespace(to_dict=lambda: {"transfer": {"c4": c4}})
        return SimpleNamespace(name=name, label=name, configs={0: config})

    def result(name: str, samples: float, hours: float, reached: bool) -> SimpleNamespace:
        summary = {"samples": samples * 1e6, "wall_s": hours * 3600, "finished": reached}
        return SimpleNamespace(job=SimpleNamespace(group=name), finished=True, summary=summary)

    groups = [group("base", 1.0), group("low", 0.25)]
    results = [result("base", 1.0, 0.2, True), result("base", 2.0, 0.3, True),
               result("low", 8.0, 1.2, False), result("low", 1.5, 0.3, True)]
    axes: dict[str, object] = {}
    figure = Figure()
    figures.sweep(SimpleNamespace(groups=groups, sweep=["transfer.c4"]), results,
                  lambda name: axes.setdefault(name, figure.subplots()))
    ax = axes["transfer.c4"]
    runs = sorted((round(float(line.get_xdata()[0]), 2), float(line.get_ydata()[0]), line.get_markerfacecolor())
                  for line in ax.lines if line.get_marker() == "D")
    # c4 0.25 sorts left of 1.0; the run stopped at its budget is hollow, the others filled
    assert runs == [(-0.08, 1.5, "tab:blue"), (-0.08, 8.0, "white"), (0.92, 1.0, "tab:blue"), (0.92, 2.0, "tab:blue")]
