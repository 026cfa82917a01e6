"""The spec loader: the shipped specs, overlays deep-merged onto the base, shared run folders, and one-line errors
naming the key for bad specs (no training, no Ray)."""

from __future__ import annotations

from pathlib import Path

import pytest

from prpd_core.errors import PrpdError
from prpd_core.experiments import figures, report, rundir
from prpd_core.experiments.spec import COLUMNS, FIGURES, SPEC_DIR, Evaluation, load_spec, spec_names
from prpd_core.machine import machine_cores
from tests.experiments.conftest import TOY_BASE, write_spec

SHIPPED = ["ablation_baseline", "alpha", "auto_interval", "cross_resolution", "dr_gap", "headline_d20",
           "headline_d20_from50", "interval", "learning_time", "loss_scale", "middle_target", "offpolicy_d70",
           "time_vs_samples", "toy_two_runs"]


def test_shipped_specs_load_with_their_runs() -> None:
    assert spec_names() == SHIPPED
    sizes = {name: len(load_spec(name).jobs(Path("/r"))) for name in SHIPPED}
    assert sizes == {"ablation_baseline": 3, "alpha": 9, "auto_interval": 9, "cross_resolution": 9, "dr_gap": 6,
                     "headline_d20": 10, "headline_d20_from50": 10, "interval": 9, "learning_time": 19,
                     "loss_scale": 15, "middle_target": 9, "offpolicy_d70": 8, "time_vs_samples": 36, "toy_two_runs": 2}
    jobs = load_spec("learning_time").jobs(Path("/r"))
    assert [j.name for j in jobs[:6]] == ["prpd/seed0", "fixed30/seed0", "fixed50/seed0", "fixed70/seed0",
                                          "mix/seed0", "prpd/seed1"]  # seed-major: early results cover every arm
    assert {j.cores for j in jobs} == {machine_cores()}  # excavation: env.workers 0 = one per core
    assert {j.cores for j in load_spec("toy_two_runs").jobs(Path("/r"))} == {1}
    gap = load_spec("dr_gap")
    assert [g.folder.as_posix() for g in gap.groups] == ["learning_time/prpd", "dr_gap/nodr"]
    assert {c.env.dr_profile for c in gap.groups[1].configs.values()} == {"nominal"}
    names = {rundir.eval_path(gap.jobs(Path("/r"))[0], ev).name for ev in gap.evaluations}
    assert {"eval_d30_paper_100ep_seed12345.json", "eval_d30_paper_100ep_seed12345_pybullet.json",
            "eval_d30_paper_100ep_seed12345_kinetic_sand.json",
            "eval_d30_paper_100ep_seed12345_rock-paper-no4.json",
            "eval_d30_nominal_100ep_seed12345_pybullet.json"} <= names and len(names) == 9
    headline = load_spec("headline_d20")
    assert headline.ratio == ("fixed20", "prpd")
    assert {tuple(c.schedule.resolutions()) for g in headline.groups for c in g.configs.values()} == {
        (70.0, 50.0, 30.0, 20.0), (20.0,)}
    from50 = {j.name: j for j in load_spec("headline_d20_from50").jobs(Path("/r"))}
    assert from50["prpd50/seed0"].config.schedule.resolutions() == [50.0, 30.0, 20.0]
    assert from50["fixed20/seed3"].run_dir == Path("/r/headline_d20/fixed20/seed3")  # the headline's own runs
    d70 = {j.name: j.config.offpolicy for j in load_spec("offpolicy_d70").jobs(Path("/r"))}
    assert (d70["sac/seed0"].target_entropy_per_action, d70["sac_h05/seed0"].target_entropy_per_action) == (-1, 0.5)


def test_overlays_merge_onto_the_base_and_keep_the_rest() -> None:
    jobs = {j.name: j for j in load_spec("learning_time").jobs(Path("/r"))}
    fixed = jobs["fixed50/seed2"].config
    assert (fixed.schedule.mode, fixed.schedule.fixed_resolution, fixed.schedule.ladder) == ("fixed", 50.0,
                                                                                              [70.0, 50.0, 30.0])
    assert fixed.seed == 2 and fixed.schedule.max_wall_s == 7200 and fixed.policy.hidden == [256, 128, 64]
    ev = jobs["fixed50/seed2"].evaluations[0]
    assert ev == Evaluation("finest", 100, "paper", 12345) and ev.resolution_for(fixed) == 30.0
    assert Evaluation("own").resolution_for(fixed) == 50.0
    zero = load_spec("alpha").jobs(Path("/r"))[1].config
    assert (zero.transfer.alpha, zero.transfer.c3) == (0.0, 0.5)


def test_a_group_from_another_spec_shares_its_run_folders() -> None:
    root = Path("/r")
    own = {j.name: j.run_dir for j in load_spec("learning_time").jobs(root)}
    cross = {j.name: j.run_dir for j in load_spec("cross_resolution").jobs(root)}
    assert cross["fixed30/seed2"] == own["fixed30/seed2"] == root / "learning_time" / "fixed30" / "seed2"
    assert "fixed30/seed3" not in cross  # three of learning_time's five seeds
    alpha = {j.name: j for j in load_spec("alpha").jobs(root)}
    baseline = {j.name: j.run_dir for j in load_spec("ablation_baseline").jobs(root)}
    assert alpha["opt/seed1"].run_dir == baseline["prpd/seed1"] == root / "ablation_baseline" / "prpd" / "seed1"
    assert alpha["opt/seed1"].config.to_dict() == load_spec("learning_time").jobs(root)[5].config.to_dict()
    assert alpha["alpha1/seed1"].run_dir == root / "alpha" / "alpha1" / "seed1"
    assert alpha["alpha1/seed0"].fork_dir == baseline["prpd/seed0"] and alpha["opt/seed0"].fork_dir is None
    loss = {j.name: j.fork_dir for j in load_spec("loss_scale").jobs(root)}
    assert loss["c3_2/seed0"] == baseline["prpd/seed0"] and loss["c4_4/seed0"] is None  # c4 acts from iteration 0
    interval = {j.name: j.fork_dir for j in load_spec("interval").jobs(root)}
    assert interval["dr40/seed2"] == baseline["prpd/seed2"]  # the same first and last rungs


def test_every_figure_and_column_has_its_code() -> None:
    assert set(figures.LAYOUTS) == set(FIGURES)
    assert report.COLUMN_HEADERS.keys() == set(COLUMNS)


GOOD_GROUP = "runs:\n  a: {}\nreport: {table: [runs], figure: learning_time}\n"


@pytest.mark.parametrize(("text", "message"), [
    (TOY_BASE + GOOD_GROUP + "runz: {}\n", "unknown key 'runz' (known: description, paper, base, seeds"),
    (TOY_BASE + "runs:\n  a: {overlays: {}}\nreport: {table: [runs], figure: learning_time}\n",
     "unknown key 'runs.a.overlays' (known: label, seeds, overlay, from, fork)"),
    (TOY_BASE + "runs:\n  a: {overlay: {schedule: {ladders: [1]}}}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.a.overlay: config: unknown key 'schedule.ladders'"),
    (TOY_BASE + "runs:\n  a: {overlay: {schedule: {mode: fast}}}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.a.overlay: config: schedule.mode must be one of prpd, fixed, mix; got 'fast'"),
    (TOY_BASE + "runs:\n  a: {overlay: {seed: 3}}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.a: set seeds with 'seeds'"),
    (TOY_BASE.replace("[0]", "[0, zero]") + GOOD_GROUP, "seeds must be a non-empty list of distinct integers"),
    (TOY_BASE.replace("configs/toy_smoke.yaml", "configs/nope.yaml") + GOOD_GROUP, "base: cannot read config /"),
    (TOY_BASE + GOOD_GROUP + "evaluations: [{resolution: coarsest}]\n",
     "evaluations[0].resolution must be a Δ > 0, 'own' or 'finest'; got 'coarsest'"),
    (TOY_BASE + GOOD_GROUP + "evaluations: [{resolution: 20, dr: wild}]\n",
     "evaluations[0].dr must be one of nominal, paper (or nominal+FACTOR, paper-FACTOR); got 'wild'"),
    (TOY_BASE + GOOD_GROUP + "evaluations: [{resolution: 20, ground: ''}]\n",
     "evaluations[0].ground must be a non-empty string, got ''"),
    (TOY_BASE + GOOD_GROUP + "evaluations: [{resolution: 20, episodes: 0}]\n", "evaluations[0].episodes must be"),
    (TOY_BASE + "runs:\n  a: {}\nreport: {table: [runs], figure: pie}\n", "report.figure must be one of learning_time"),
    (TOY_BASE + "runs:\n  a: {}\nreport: {table: [speed], figure: learning_time}\n", "report.table: unknown 'speed'"),
    (TOY_BASE + "runs:\n  a: {}\nreport: {table: [evaluations], figure: learning_time}\n",
     "report.table asks for 'evaluations' but the spec has none"),
    (TOY_BASE + "runs:\n  a: {}\nreport: {table: [runs], figure: sweep, sweep: [transfer.c5]}\n",
     "report.sweep: 'transfer.c5' is no config key"),
    (TOY_BASE + "runs:\n  'a b': {}\nreport: {table: [runs], figure: learning_time}\n", "runs.a b: a run group's name"),
    (TOY_BASE + "runs:\n  b: {from: other/nope}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.b.from: other has no run group 'nope' (known: a)"),
    (TOY_BASE + "runs:\n  b: {from: other/a, seeds: [9]}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.b.seeds: seed 9 is not one of other/a's seeds [0]"),
    (TOY_BASE + "runs:\n  b: {from: bad/a}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.b.from: bad/a leads back to bad (a cycle)"),
    (TOY_BASE + "runs:\n  b: {overlay: {transfer: {c4: 4}}, fork: other/a}\n"
                "report: {table: [runs], figure: learning_time}\n",
     "runs.b.fork: its config differs from other/a's in transfer.c4; a fork may change only transfer.alpha"),
    (TOY_BASE + "runs:\n  b: {seeds: [0, 5], fork: other/a}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.b.fork: seed 5 is not one of other/a's seeds [0]"),
    (TOY_BASE + "runs:\n  b: {from: other/a, fork: other/a}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.b: 'from' takes no overlay or fork"),
    (TOY_BASE + "runs:\n  a: {}\nreport: {table: [runs], figure: learning_time, ratio: [a, z]}\n",
     "report.ratio must be [GROUP, OTHER_GROUP] of this spec's groups (a), got ['a', 'z']"),
    (TOY_BASE + "runs:\n  a: {}\nreport: {table: [runs, milestones], figure: learning_time}\n",
     "report.milestones goes with the table column 'milestones', and only with it"),
    (TOY_BASE + "runs:\n  a: {}\nreport: {table: [milestones], figure: learning_time,\n"
                "         milestones: {levels: [0.5, 0.2]}}\n",
     "report.milestones.levels must be increasing training success levels in (0, 1], got [0.5, 0.2]"),
    (TOY_BASE + "runs:\n  a: {}\nreport: {table: [milestones], figure: learning_time,\n"
                "         milestones: {levels: [0.5], window: 0}}\n",
     "report.milestones.window must be an integer >= 1 (iterations), got 0"),
    ("description: x\nruns: {a: {}}\nreport: {table: [runs], figure: learning_time}\n",
     "runs.a needs the spec's 'base' config"),
])
def test_bad_specs_give_one_line_naming_the_key(specs: Path, text: str, message: str) -> None:
    write_spec(specs, "other", TOY_BASE + GOOD_GROUP)
    write_spec(specs, "bad", text)
    with pytest.raises(PrpdError) as err:
        load_spec("bad", specs)
    assert str(err.value).startswith("experiment bad: ") and message in str(err.value)
    assert "\n" not in str(err.value)


def test_an_unknown_spec_lists_the_known_ones() -> None:
    with pytest.raises(PrpdError, match=r"no experiment 'nope' in .*experiments \(known: ablation_baseline, alpha, "
                                        r"auto_interval, cross_resolution, dr_gap, headline_d20"):
        load_spec("nope", SPEC_DIR)


def test_only_picks_groups_and_runs_in_its_order(tmp_path: Path) -> None:
    from prpd_core.experiments.runs import select_jobs

    jobs = load_spec("learning_time").jobs(tmp_path)
    assert [j.name for j in select_jobs(jobs, ["prpd/seed2", "fixed30/seed2"])] == ["prpd/seed2", "fixed30/seed2"]
    assert [j.name for j in select_jobs(jobs, ["fixed70"])] == ["fixed70/seed0", "fixed70/seed1", "fixed70/seed2"]
    assert select_jobs(jobs, None) == jobs
    with pytest.raises(PrpdError, match="no run or group 'prdp'"):
        select_jobs(jobs, ["prdp"])


def test_the_studies_time_to_target_uses_the_confirmed_final_test() -> None:
    for name in ("learning_time", "alpha", "interval", "middle_target", "loss_scale", "auto_interval"):
        for group in load_spec(name).groups:
            assert {c.schedule.final_test for c in group.configs.values()} == {"evaluation"}, (name, group.name)
    assert "confirmed by 100 deterministic episodes" in report.final_test_line(load_spec("learning_time"))
