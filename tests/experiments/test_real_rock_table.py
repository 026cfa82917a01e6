"""The real-rock table in simulation: the rig's four bucket starts per cell, the paper's layout, a rerun that
resumes from results.json, and refused settings."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from prpd_core.errors import PrpdError
from prpd_core.experiments.real_rock_table import TableSettings, markdown, run_table
from prpd_core.robot.rig_positions import bucket_starts_around, rock_positions
from prpd_core.sim.env import EnvConfig, ExcavationVecEnv

POLICY = str(Path(__file__).resolve().parents[2] / "policies" / "prpd_cpu_seed1" / "policy.npz")


def test_the_bucket_starts_put_the_rock_where_the_rig_protocol_does():
    starts = bucket_starts_around()
    for (angle, rx, ry), start in zip(rock_positions((0.0, 0.0, 0.08, 0.0)), starts, strict=True):
        # the rig: rock = bucket + r(cos, sin); here the rock at the origin: bucket = -r(cos, sin)
        assert (start[0], start[1]) == pytest.approx((-rx, -ry)), angle
    env = ExcavationVecEnv(EnvConfig(resolution_mm=70, num_envs=4, dr_profile="nominal", bucket_starts=starts))
    try:
        scenes = np.array([s.bucket_start for s in env.scenes])
        assert scenes[:, :2] == pytest.approx(np.array(starts)[:, :2])
    finally:
        env.close()
    with pytest.raises(PrpdError, match="outside the workspace"):
        EnvConfig(bucket_starts=[[0.5, 0.0, 0.08, 0.0]]).validated()


def test_a_table_in_the_papers_layout_that_resumes(tmp_path: Path, capsys: pytest.CaptureFixture):
    st = TableSettings({"PRPD": (POLICY,)}, resolution=50, rocks=("paper:no4",), grounds=("silica_sand",
                                                                                        "plastic_pellets"))
    result = run_table(st, tmp_path)
    cells = json.loads((tmp_path / "results.json").read_text())["cells"]
    assert len(cells) == 2 and all(c["trials"] == 4 for c in cells.values())
    row = result["table"]["PRPD"]["rocks"]["paper:no4"]
    assert markdown(st, result["table"]).splitlines()[2] == (
        f"| PRPD | 4 | {row['silica_sand'][0]} / {row['plastic_pellets'][0]} | {result['table']['PRPD']['rate']:.1%} |")
    per_policy = result["table"]["PRPD"]["policies"][POLICY]
    assert per_policy == [row["silica_sand"][0] + row["plastic_pellets"][0], 8]  # one file: the row's total
    capsys.readouterr()
    again = run_table(st, tmp_path)
    assert again["cells"] == result["cells"] and capsys.readouterr().out == ""  # nothing rerun
    with pytest.raises(PrpdError, match="holds a table of other settings"):
        run_table(TableSettings({"PRPD": (POLICY,)}, resolution=40, rocks=st.rocks, grounds=st.grounds), tmp_path)


def test_bad_table_settings_are_refused_before_anything_runs(tmp_path: Path):
    with pytest.raises(PrpdError, match="no such policy file"):
        run_table(TableSettings({"PRPD": ("nope.npz",)}), tmp_path)
    with pytest.raises(PrpdError, match="unknown ground 'mud'"):
        run_table(TableSettings({"PRPD": (POLICY,)}, grounds=("mud",)), tmp_path)
    with pytest.raises(PrpdError, match="thinner than one cube at Δ70"):
        run_table(TableSettings({"PRPD": (POLICY,)}, resolution=70), tmp_path)
    (tmp_path / "results.json").write_text("{half")
    with pytest.raises(PrpdError, match=r"results\.json is unreadable"):
        run_table(TableSettings({"PRPD": (POLICY,)}, resolution=50), tmp_path)
    assert (tmp_path / "results.json").read_text() == "{half"  # kept for the user
    with pytest.raises(PrpdError, match="at least one method"):
        run_table(TableSettings({}), tmp_path)
