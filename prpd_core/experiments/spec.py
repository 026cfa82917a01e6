"""Experiment specs: a YAML file naming run groups (base config + overlay x seeds), evaluations and a report.

``load_spec(name, folder)`` reads ``folder/NAME.yaml`` into an ``ExperimentSpec``; every run's config is built
(the base config file's data, the spec's overlay and the group's merged by ``merge_config``, then
``config_from_dict``) and checked while the
spec loads. Any problem raises ``PrpdError`` with one line naming the key. The format: docs/experiments/README.md.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from prpd_core.errors import PrpdError
from prpd_core.experiments.drop import DropSpec
from prpd_core.experiments.milestones import DEFAULT_WINDOW, MilestoneSpec
from prpd_core.rl.config import DR_PROFILES, RunConfig, config_from_dict, is_dr_profile, merge_config, read_config_data
from prpd_core.rl.fork import ALLOWED, refused_keys
from prpd_core.rl.runner import differing_keys, without_budget
from prpd_core.rl.tasks import resolve_task
from prpd_core.values import is_count, is_number

REPO = Path(__file__).resolve().parents[2]
SPEC_DIR = REPO / "experiments"
RUNS_DIR = REPO / "runs" / "experiments"
REPORT_DIR = REPO / "docs" / "experiments"

SPEC_KEYS = ("description", "paper", "base", "seeds", "overlay", "runs", "evaluations", "report")
GROUP_KEYS = ("label", "seeds", "overlay", "from", "fork")
EVAL_OVERRIDES = ("backend", "rock", "ground")
"""An evaluation's optional keys: what it runs other than the run trained on (``prpd eval``'s options)."""
EVAL_KEYS = ("resolution", "episodes", "dr", "seed", *EVAL_OVERRIDES)
REPORT_KEYS = ("table", "figure", "sweep", "ratio", "drop", "milestones")
COLUMNS = ("runs", "reached", "iterations", "samples", "wall_h", "wall_h_pooled", "rung_samples", "throughput",
           "milestones", "evaluations")
"""Table columns a report may ask for (prpd_core/experiments/report.py)."""
FIGURES = ("learning_time", "cross_resolution", "drop", "rung_samples", "sweep")
"""Figures a report may draw (prpd_core/experiments/figures.py)."""
NAMED_RESOLUTIONS = ("own", "finest")
_NAME = re.compile(r"[A-Za-z0-9_-]+")


@dataclass(frozen=True)
class Evaluation:
    """`prpd eval` of each run's final policy: at ``resolution`` Δ ("own": the Δ it trained at last, "finest":
    its ladder's finest, or a number), ``episodes`` deterministic episodes, DR profile ``dr``, scene ``seed``;
    optionally on another ``backend`` (engine), ``rock`` or ``ground`` than the run trained on."""

    resolution: float | str
    episodes: int = 100
    dr: str = "paper"
    seed: int = 12345
    backend: str | None = None
    rock: str | None = None
    ground: str | None = None

    @property
    def overrides(self) -> dict[str, str]:
        """The given ones of ``EVAL_OVERRIDES``, in that order (``prpd eval --backend/--rock/--ground``)."""
        return {k: getattr(self, k) for k in EVAL_OVERRIDES if getattr(self, k) is not None}

    @property
    def options(self) -> dict[str, str]:
        """The task options the evaluation replaces (its overrides but the engine)."""
        return {k: v for k, v in self.overrides.items() if k != "backend"}

    @property
    def suffix(self) -> str:
        """What sets this evaluation's file apart from a plain one (empty for a plain one)."""
        parts = [f"rock-{v}" if k == "rock" else v for k, v in self.overrides.items()]
        return "".join("_" + p.replace(":", "-").replace("/", "-") for p in parts)

    def resolution_for(self, cfg: RunConfig) -> float:
        if self.resolution == "own":
            return cfg.schedule.resolutions()[-1]
        if self.resolution == "finest":
            return float(cfg.schedule.ladder[-1])
        return float(self.resolution)

    @property
    def label(self) -> str:
        where = f"{self.resolution} Δ" if isinstance(self.resolution, str) else f"Δ{self.resolution:g}"
        extra = "".join(f", {v}" for v in self.overrides.values())
        return f"success at {where} ({self.dr} DR{extra}, {self.episodes} ep.)"


@dataclass
class RunJob:
    """One training run (a group at one seed), then its evaluations, in ``run_dir``."""

    group: str
    seed: int
    config: RunConfig
    run_dir: Path
    evaluations: tuple[Evaluation, ...]
    fork_dir: Path | None = None
    """The run (same seed, another group) whose first shift this run starts from, where it has one."""

    @property
    def name(self) -> str:
        return f"{self.group}/seed{self.seed}"

    @property
    def cores(self) -> int:
        """Cores the run occupies: its task's simulator processes (``Task.processes``; excavation: env.workers)."""
        return resolve_task(self.config.env.task).cores(self.config.env)


@dataclass
class RunGroup:
    """A base config with an overlay, at several seeds; ``folder`` (under the runs root) holds one run per seed."""

    name: str
    label: str
    configs: dict[int, RunConfig]
    folder: Path
    fork: RunGroup | None = None
    """The group whose runs at the same seeds this group's runs fork from at their first shift (``fork``)."""


@dataclass
class ExperimentSpec:
    """A study: its run groups, the evaluations of every run's policy and the table and figure of its report."""

    name: str
    path: Path
    description: str
    paper: str
    groups: list[RunGroup]
    evaluations: list[Evaluation]
    table: list[str]
    figure: str
    sweep: list[str] = field(default_factory=list)
    ratio: tuple[str, str] | None = None
    """(slower group, faster group): the report gives the ratio of their mean time and samples to target."""
    drop: DropSpec | None = None
    """The report gives the drop in each evaluation's success from one group to another (``drop.py``)."""
    milestones: MilestoneSpec | None = None
    """The ``milestones`` column's training success levels (``milestones.py``)."""

    def jobs(self, runs_root: Path) -> list[RunJob]:
        """Every run, seed-major (each group's first seed, then each group's second, ...): early results cover
        every group."""
        seeds = {g.name: list(g.configs) for g in self.groups}
        depth = max(len(s) for s in seeds.values())
        jobs = []
        for i in range(depth):
            for g in self.groups:
                if i < len(seeds[g.name]):
                    seed = seeds[g.name][i]
                    fork_dir = runs_root / g.fork.folder / f"seed{seed}" if g.fork else None
                    jobs.append(RunJob(g.name, seed, g.configs[seed], runs_root / g.folder / f"seed{seed}",
                                       tuple(self.evaluations), fork_dir))
        return jobs


def spec_names(folder: Path = SPEC_DIR) -> list[str]:
    """The specs in ``folder`` (``NAME.yaml``), sorted."""
    return sorted(p.stem for p in Path(folder).glob("*.yaml"))


def load_spec(name: str, folder: Path = SPEC_DIR, _chain: tuple[str, ...] = ()) -> ExperimentSpec:
    """Read and check ``folder/NAME.yaml``; a name that is not there lists the known ones."""
    folder = Path(folder)
    path = folder / f"{name}.yaml"
    if not path.is_file():
        raise PrpdError(f"no experiment '{name}' in {folder} (known: {', '.join(spec_names(folder)) or 'none'})")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise PrpdError(f"experiment {name}: {path} is not valid YAML: {str(exc).splitlines()[0]}") from exc
    return _Parser(name, folder, _chain).spec(path, data)


class _Parser:
    """Builds one spec; every message starts with ``experiment NAME:`` and names the dotted key."""

    def __init__(self, name: str, folder: Path, chain: tuple[str, ...]) -> None:
        self.name, self.folder, self.chain = name, folder, (*chain, name)

    def fail(self, message: str) -> PrpdError:
        return PrpdError(f"experiment {self.name}: {message}")

    def mapping(self, where: str, data: Any, known: tuple[str, ...], required: tuple[str, ...] = ()) -> dict:
        if not isinstance(data, dict):
            raise self.fail(f"{where or 'the file'} must be a mapping, got {data!r}")
        prefix = f"{where}." if where else ""
        unknown = sorted(set(data) - set(known), key=str)
        if unknown:
            raise self.fail(f"unknown key '{prefix}{unknown[0]}' (known: {', '.join(known)})")
        missing = [k for k in required if k not in data]
        if missing:
            raise self.fail(f"'{prefix}{missing[0]}' is required")
        return data

    def text(self, where: str, value: Any) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(f"{where} must be a non-empty string, got {value!r}")
        return value

    def seeds(self, where: str, value: Any) -> list[int]:
        ok = isinstance(value, list) and value and all(isinstance(s, int) and not isinstance(s, bool) for s in value)
        if not ok or len(set(value)) != len(value):
            raise self.fail(f"{where} must be a non-empty list of distinct integers, got {value!r}")
        return list(value)

    def names(self, where: str, value: Any, known: tuple[str, ...]) -> list[str]:
        if not isinstance(value, list) or not value:
            raise self.fail(f"{where} must be a non-empty list (of {', '.join(known)}), got {value!r}")
        for item in value:
            if item not in known:
                raise self.fail(f"{where}: unknown {item!r} (known: {', '.join(known)})")
        return list(value)

    def spec(self, path: Path, data: Any) -> ExperimentSpec:
        data = self.mapping("", data, SPEC_KEYS, ("description", "runs", "report"))
        runs = data["runs"]
        if not isinstance(runs, dict) or not runs:
            raise self.fail(f"runs must be a non-empty mapping of run groups, got {runs!r}")
        overlay = data.get("overlay", {})
        if not isinstance(overlay, dict):
            raise self.fail(f"overlay must be a mapping, got {overlay!r}")
        base = None
        if "base" in data:
            base = self.base(self.text("base", data["base"]))
        seeds = self.seeds("seeds", data["seeds"]) if "seeds" in data else None
        groups = [self.group(str(gname), entry, base, overlay, seeds) for gname, entry in runs.items()]
        evaluations = [self.evaluation(f"evaluations[{i}]", e) for i, e in enumerate(data.get("evaluations") or [])]
        report = self.mapping("report", data["report"], REPORT_KEYS, ("table", "figure"))
        figure = report["figure"]
        if figure not in FIGURES:
            raise self.fail(f"report.figure must be one of {', '.join(FIGURES)}; got {figure!r}")
        table = self.names("report.table", report["table"], COLUMNS)
        if "evaluations" in table and not evaluations:
            raise self.fail("report.table asks for 'evaluations' but the spec has none")
        if ("sweep" in report) != (figure == "sweep"):
            raise self.fail("report.sweep goes with report.figure 'sweep', and only with it")
        sweep = self.sweep(report["sweep"], groups) if figure == "sweep" else []
        ratio = self.ratio(report["ratio"], groups) if "ratio" in report else None
        drop = self.drop(report["drop"], groups) if "drop" in report else None
        if drop is not None and not evaluations:
            raise self.fail("report.drop compares evaluations but the spec has none")
        if ("milestones" in report) != ("milestones" in table):
            raise self.fail("report.milestones goes with the table column 'milestones', and only with it")
        milestones = self.milestones(report["milestones"]) if "milestones" in report else None
        return ExperimentSpec(self.name, path, self.text("description", data["description"]),
                              self.text("paper", data["paper"]) if "paper" in data else "", groups, evaluations,
                              table, figure, sweep, ratio, drop, milestones)

    def base(self, text: str) -> dict:
        """The base config as a mapping (its own ``base:`` chain merged in), from the repository root."""
        try:
            return read_config_data(Path(text) if Path(text).is_absolute() else REPO / text)
        except PrpdError as exc:
            raise self.fail(f"base: {exc}") from None

    def group(self, gname: str, entry: Any, base: dict | None, overlay: dict, seeds: list[int] | None) -> RunGroup:
        where = f"runs.{gname}"
        if not _NAME.fullmatch(gname):
            raise self.fail(f"{where}: a run group's name is a folder name (letters, digits, _ and -)")
        entry = self.mapping(where, {} if entry is None else entry, GROUP_KEYS)
        label = self.text(f"{where}.label", entry["label"]) if "label" in entry else None
        own_seeds = self.seeds(f"{where}.seeds", entry["seeds"]) if "seeds" in entry else None
        if "from" in entry:
            if "overlay" in entry or "fork" in entry:
                raise self.fail(f"{where}: 'from' takes no overlay or fork (its runs are the other spec's)")
            return self.borrowed(gname, self.text(f"{where}.from", entry["from"]), label, own_seeds)
        if base is None:
            raise self.fail(f"{where} needs the spec's 'base' config")
        group_overlay = entry.get("overlay", {})
        if not isinstance(group_overlay, dict):
            raise self.fail(f"{where}.overlay must be a mapping, got {group_overlay!r}")
        if "seed" in group_overlay or "seed" in overlay:
            raise self.fail(f"{where}: set seeds with 'seeds', not with an overlay's 'seed'")
        run_seeds = own_seeds or seeds
        if run_seeds is None:
            raise self.fail(f"{where} has no seeds (give the spec's 'seeds' or {where}.seeds)")
        merged = merge_config(merge_config(base, overlay), group_overlay)
        configs = {}
        for seed in run_seeds:
            try:
                configs[seed] = config_from_dict({**merged, "seed": seed})
            except PrpdError as exc:
                raise self.fail(f"{where}.overlay: {exc}") from None
        fork = self.fork(where, self.text(f"{where}.fork", entry["fork"]), configs) if "fork" in entry else None
        return RunGroup(gname, label or gname, configs, Path(self.name) / gname, fork)

    def fork(self, where: str, source: str, configs: dict[int, RunConfig]) -> RunGroup:
        """Another spec's group ``source`` (SPEC/GROUP) that ``configs`` fork from: it has their seeds, and its
        configs differ from them only where a fork may (``prpd_core/rl/fork.py``)."""
        found = self.other_group(f"{where}.fork", source)
        for seed, cfg in configs.items():
            if seed not in found.configs:
                raise self.fail(f"{where}.fork: seed {seed} is not one of {source}'s seeds {list(found.configs)}")
            if cfg.policy.algo != "ppo":
                raise self.fail(f"{where}.fork: only PPO runs fork (an off-policy run keeps its replay beside its "
                                "last checkpoint only)")
            theirs, mine = found.configs[seed].to_dict(), cfg.to_dict()
            refused = refused_keys(differing_keys(without_budget(theirs), without_budget(mine)), theirs, mine)
            if refused:
                raise self.fail(f"{where}.fork: its config differs from {source}'s in {', '.join(refused)}; {ALLOWED}")
        return found

    def other_group(self, where: str, source: str) -> RunGroup:
        """The run group ``source`` (SPEC/GROUP) of another spec; ``where`` names the key that gave it."""
        spec_name, _, gname = source.partition("/")
        if not gname:
            raise self.fail(f"{where} must be SPEC/GROUP, got {source!r}")
        if spec_name in self.chain:
            raise self.fail(f"{where}: {source} leads back to {spec_name} (a cycle)")
        try:
            other = load_spec(spec_name, self.folder, self.chain)
        except PrpdError as exc:
            raise self.fail(f"{where}: {exc}") from None
        found = next((g for g in other.groups if g.name == gname), None)
        if found is None:
            raise self.fail(f"{where}: {spec_name} has no run group '{gname}' "
                            f"(known: {', '.join(g.name for g in other.groups)})")
        return found

    def borrowed(self, name: str, source: str, label: str | None, seeds: list[int] | None) -> RunGroup:
        """Another spec's group under the name ``name``: the same run folders, optionally at fewer seeds."""
        where = f"runs.{name}"
        found = self.other_group(f"{where}.from", source)
        extra = sorted(set(seeds or []) - set(found.configs))
        if extra:
            raise self.fail(f"{where}.seeds: seed {extra[0]} is not one of {source}'s seeds {list(found.configs)}")
        configs = {s: found.configs[s] for s in seeds} if seeds else found.configs
        return RunGroup(name, label or found.label, configs, found.folder)

    def evaluation(self, where: str, data: Any) -> Evaluation:
        data = self.mapping(where, data, EVAL_KEYS, ("resolution",))
        res = data["resolution"]
        if not ((is_number(res) and res > 0) or res in NAMED_RESOLUTIONS):
            raise self.fail(f"{where}.resolution must be a Δ > 0, 'own' or 'finest'; got {res!r}")
        for key in EVAL_OVERRIDES:
            if key in data and not (isinstance(data[key], str) and data[key]):
                raise self.fail(f"{where}.{key} must be a non-empty string, got {data[key]!r}")
        ev = Evaluation(float(res) if is_number(res) else res, data.get("episodes", 100), data.get("dr", "paper"),
                        data.get("seed", 12345), *(data.get(k) for k in EVAL_OVERRIDES))
        if not is_count(ev.episodes):
            raise self.fail(f"{where}.episodes must be an integer >= 1, got {ev.episodes!r}")
        if not is_dr_profile(ev.dr):
            raise self.fail(f"{where}.dr must be one of {', '.join(DR_PROFILES)} (or nominal+FACTOR, "
                            f"paper-FACTOR); got {ev.dr!r}")
        if not isinstance(ev.seed, int) or isinstance(ev.seed, bool):
            raise self.fail(f"{where}.seed must be an integer, got {ev.seed!r}")
        return ev

    def ratio(self, value: Any, groups: list[RunGroup]) -> tuple[str, str]:
        """``[A, B]``: two different run groups of this spec, A's time and samples to be divided by B's."""
        names = [g.name for g in groups]
        pair = isinstance(value, list) and len(value) == 2 and value[0] != value[1]
        if not (pair and all(v in names for v in value)):
            raise self.fail(f"report.ratio must be [GROUP, OTHER_GROUP] of this spec's groups ({', '.join(names)}), "
                            f"got {value!r}")
        return value[0], value[1]

    def drop(self, value: Any, groups: list[RunGroup]) -> DropSpec:
        """``{from: GROUP, to: OTHER_GROUP, paper: [FROM_RATE, TO_RATE]}`` (``paper`` optional, rates in [0, 1])."""
        entry = self.mapping("report.drop", value, ("from", "to", "paper"), ("from", "to"))
        names = [g.name for g in groups]
        start, end = entry["from"], entry["to"]
        if start not in names or end not in names or start == end:
            raise self.fail(f"report.drop: from and to must be two different groups of this spec ({', '.join(names)}), "
                            f"got {start!r} and {end!r}")
        paper = entry.get("paper")
        if paper is not None:
            rates = isinstance(paper, list) and len(paper) == 2 and all(is_number(r) and 0 <= r <= 1 for r in paper)
            if not rates:
                raise self.fail(f"report.drop.paper must be [FROM_RATE, TO_RATE], success rates in [0, 1]; "
                                f"got {paper!r}")
            paper = (float(paper[0]), float(paper[1]))
        return DropSpec(start, end, paper)

    def milestones(self, value: Any) -> MilestoneSpec:
        """``{levels: [SUCCESS, ...], window: ITERATIONS}``: levels in (0, 1], increasing; window optional."""
        entry = self.mapping("report.milestones", value, ("levels", "window"), ("levels",))
        levels, window = entry["levels"], entry.get("window", DEFAULT_WINDOW)
        valid = isinstance(levels, list) and levels and all(is_number(v) and 0 < v <= 1 for v in levels)
        if not valid or list(levels) != sorted(set(levels)):
            raise self.fail(f"report.milestones.levels must be increasing training success levels in (0, 1], "
                            f"got {levels!r}")
        if not is_count(window):
            raise self.fail(f"report.milestones.window must be an integer >= 1 (iterations), got {window!r}")
        return MilestoneSpec(tuple(float(v) for v in levels), window)

    def sweep(self, value: Any, groups: list[RunGroup]) -> list[str]:
        """Dotted config keys the 'sweep' figure puts on its x axes; each must exist in the run configs."""
        if not isinstance(value, list) or not value or not all(isinstance(k, str) for k in value):
            raise self.fail(f"report.sweep must be a non-empty list of dotted config keys, got {value!r}")
        config = next(iter(groups[0].configs.values())).to_dict()
        for key in value:
            node: Any = config
            for part in key.split("."):
                if not isinstance(node, dict) or part not in node:
                    raise self.fail(f"report.sweep: {key!r} is no config key")
                node = node[part]
        return list(value)
