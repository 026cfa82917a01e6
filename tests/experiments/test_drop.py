"""The report's drop section: one group's success over another's per evaluation, its interval, the paper's row."""

from __future__ import annotations

from pathlib import Path

import pytest

from prpd_core.errors import PrpdError
from prpd_core.experiments.drop import difference_of_means, markdown
from prpd_core.experiments.spec import load_spec
from tests.experiments.conftest import TOY_BASE, write_spec


def test_difference_of_means_and_its_interval() -> None:
    value, low, high = difference_of_means([0.9, 1.0], [0.5, 0.7])
    assert value == pytest.approx(0.35)
    assert 0.2 <= low < value < high <= 0.5  # resampled means: (0.9..1.0) - (0.5..0.7)
    assert difference_of_means([0.8], [0.8]) == pytest.approx((0.0, 0.0, 0.0))


def test_the_section_has_a_row_per_evaluation_and_the_papers_drop() -> None:
    lines = markdown("with DR", "w/o DR", [("Δ30 paper", [0.9, 1.0], [0.5, 0.7]), ("Δ30 nominal", [0.94], [0.6]),
                                          ("Δ30 pybullet", [0.9], [])], (0.881, 0.517))
    rows = [ln for ln in lines if ln.startswith("| Δ30") or ln.startswith("| the paper")]
    assert rows[0].startswith("| Δ30 paper | 95.0 % (n=2) | 60.0 % (n=2) | **+35.0** [")
    assert rows[1] == "| Δ30 nominal | 94.0 % (n=1) | 60.0 % (n=1) | **+34.0** |"  # one seed: no interval
    assert rows[2] == "| Δ30 pybullet | 90.0 % (n=1) | – | not yet: each group needs a run with this evaluation |"
    assert rows[3] == "| the paper (what the report mirrors) | 88.1 % | 51.7 % | +36.4 |"


def test_the_dr_gap_spec_asks_for_it() -> None:
    drop = load_spec("dr_gap").drop
    assert (drop.start, drop.end, drop.paper) == ("dr", "nodr", (0.881, 0.517))


@pytest.mark.parametrize(("drop", "message"), [
    ("{from: a, to: a}", "report.drop: from and to must be two different groups of this spec (a, b), got 'a' and 'a'"),
    ("{from: a}", "'report.drop.to' is required"),
    ("{from: a, to: b, paper: [88.1, 51.7]}", "report.drop.paper must be [FROM_RATE, TO_RATE], success rates in"),
    ("{from: a, to: b, by: 2}", "unknown key 'report.drop.by'"),
])
def test_a_bad_drop_gives_one_line(tmp_path: Path, drop: str, message: str) -> None:
    write_spec(tmp_path, "bad", TOY_BASE + "runs:\n  a: {}\n  b: {}\nevaluations: [{resolution: 20}]\n"
               f"report: {{table: [runs], figure: learning_time, drop: {drop}}}\n")
    with pytest.raises(PrpdError, match=r"^experiment bad: ") as err:
        load_spec("bad", tmp_path)
    assert message in str(err.value)


def test_a_drop_needs_evaluations(tmp_path: Path) -> None:
    write_spec(tmp_path, "bad", TOY_BASE + "runs:\n  a: {}\n  b: {}\n"
               "report: {table: [runs], figure: learning_time, drop: {from: a, to: b}}\n")
    with pytest.raises(PrpdError, match=r"report\.drop compares evaluations but the spec has none"):
        load_spec("bad", tmp_path)
