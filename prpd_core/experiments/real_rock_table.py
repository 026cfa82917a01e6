"""The paper's real-rock table ("Sim-to-real experiment") in simulation: per method, the nine rocks on the
three grounds, each cell 5 policies x the rig's 4 start positions = 20 trials.

It runs in the batched environment, not through the nodes: the same rock placements as the rig protocol
(``prpd_core.robot.rig_positions``: the rock at 0/60/120/180 degrees on a 100 mm circle around the bucket's
start), one environment per position, each policy's deterministic actor, so a cell costs 5 short
evaluations instead of 20 real-time node trials. ``prpd ros eval --rig --rehearse`` runs one rock through the
nodes for the same protocol. Each finished cell is written to ``results.json`` at once; a rerun with the same
settings skips it (an interrupted table resumes).

The rocks weigh the DR's 1 kg (± 20 %) whatever their size (``rock_mass``), as the paper's simulator trained
them: the real rocks are wood and printed plastic, and light rocks are not trustworthy in Newton yet
(docs/decisions.md, "Rock library").
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prpd_core.atomic_file import write_atomic
from prpd_core.errors import PrpdError
from prpd_core.rl.evaluate_policy import EvalRequest, evaluate_policy_file
from prpd_core.robot.rig_positions import RIG_ANGLES_DEG, bucket_starts_around
from prpd_core.sim.grounds import GROUNDS
from prpd_core.sim.rocks import PAPER_ROCKS, parse_rock
from prpd_core.sim.scene import shaped_rock_cells

PAPER_ROCK_SPECS = tuple(f"paper:{name}" for name in PAPER_ROCKS)
RESULTS = "results.json"
PAPER_OURS = {"with DR": 0.881, "without DR": 0.517}
"""The paper's average success over its table, PRPD with and without DR (its text)."""


@dataclass(frozen=True)
class TableSettings:
    """Which methods (name -> policy files) run on which rocks and grounds, at which Δ, DR and seed."""

    methods: dict[str, tuple[str, ...]]
    resolution: float = 30.0
    dr: str = "nominal"
    backend: str = "newton"
    seed: int = 12345
    rocks: tuple[str, ...] = PAPER_ROCK_SPECS
    grounds: tuple[str, ...] = tuple(GROUNDS)
    rock_mass: float = 1.0
    workers: int = 1

    def validated(self) -> TableSettings:
        """Self after checking every value (one-line PrpdError), before anything runs."""
        if not self.methods or any(not files for files in self.methods.values()):
            raise PrpdError("the table needs at least one method with at least one policy file")
        for files in self.methods.values():
            for f in files:
                if not Path(f).is_file():
                    raise PrpdError(f"no such policy file: {f}")
        for rock in self.rocks:
            spec = parse_rock(rock)
            if not spec.is_random:
                shaped_rock_cells(spec, self.resolution * 1e-3)  # a rock thinner than a cube at Δ: refused now
        for ground in self.grounds:
            if ground not in GROUNDS:
                raise PrpdError(f"unknown ground {ground!r}; choose from {', '.join(GROUNDS)}")
        return self

    def key(self) -> dict:
        """What a cached cell must match to be reused."""
        return {"resolution": self.resolution, "dr": self.dr, "backend": self.backend, "seed": self.seed,
                "rock_mass": self.rock_mass}


def _cell_id(method: str, rock: str, ground: str, policy_sha256: str) -> str:
    """A cell's key: the policy by its content, so that a moved or renamed file keeps its cells."""
    return f"{method}|{rock}|{ground}|{policy_sha256[:16]}"


def _sha256(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run_table(st: TableSettings, out_dir: Path, log: Callable[[str], None] = print) -> dict:
    """Run every missing cell, writing ``out_dir/results.json`` after each; returns the results."""
    st = st.validated()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / RESULTS
    try:
        saved = json.loads(path.read_text()) if path.is_file() else {}
    except (OSError, ValueError) as exc:  # never overwrite cells that cost minutes with an empty table
        raise PrpdError(f"{path} is unreadable ({str(exc).splitlines()[0]}): move it away to start the table "
                        "anew") from None
    if saved and saved.get("settings") != st.key():
        raise PrpdError(f"{path} holds a table of other settings ({saved.get('settings')}, these {st.key()}): "
                        "give another --out, or move it away")
    cells = saved.get("cells", {})
    starts = bucket_starts_around()
    sha = {p: _sha256(p) for files in st.methods.values() for p in files}
    todo = [(m, r, g, p) for m, files in st.methods.items() for r in st.rocks for g in st.grounds for p in files]
    t0, done_now = time.monotonic(), 0
    for i, (method, rock, ground, policy) in enumerate(todo, 1):
        cid = _cell_id(method, rock, ground, sha[policy])
        if cid in cells:
            continue
        record = evaluate_policy_file(EvalRequest(
            policy, st.resolution, episodes=len(starts), dr=st.dr, backend=st.backend, num_envs=len(starts),
            seed=st.seed, workers=st.workers,
            options={"rock": rock, "ground": ground, "rock_mass": st.rock_mass, "bucket_starts": starts}),
            log=lambda line: None)
        cells[cid] = {"successes": record["successes"], "trials": record["episodes"],
                      "policy_sha256": record["policy_sha256"]}
        write_atomic(path, json.dumps({"settings": st.key(), "cells": cells}, indent=1).encode())
        done_now += 1
        eta = (time.monotonic() - t0) / done_now * sum(_cell_id(m, r, g, sha[p]) not in cells for m, r, g, p in todo)
        log(f"[{i}/{len(todo)}] {method}, {rock}, {ground}, {Path(policy).parent.name}/{Path(policy).name}: "
            f"{record['successes']}/{record['episodes']} (about {eta / 60:.0f} min left)")
    return {"settings": {**st.key(), "methods": {k: list(v) for k, v in st.methods.items()}},
            "cells": cells, "table": summarise(st, cells, sha)}


def summarise(st: TableSettings, cells: dict, sha: dict[str, str]) -> dict:
    """method -> rock -> ground -> [successes, trials], plus each method's overall rate and each of its policy
    files' [successes, trials] over every cell (``sha``: each policy file's sha256)."""
    table: dict = {}
    for method, files in st.methods.items():
        tally = {(p, r, g): np.array([cells[_cell_id(method, r, g, sha[p])][k] for k in ("successes", "trials")])
                 for p in files for r in st.rocks for g in st.grounds}
        rows = {r: {g: sum(tally[p, r, g] for p in files).tolist() for g in st.grounds} for r in st.rocks}
        per_policy = {p: sum(tally[p, r, g] for r in st.rocks for g in st.grounds).tolist() for p in files}
        total = sum(tally.values())
        table[method] = {"rocks": rows, "rate": float(total[0] / total[1]), "policies": per_policy}
    return table


def markdown(st: TableSettings, table: dict) -> str:
    """The paper's layout: one row per method, one column per rock ("a / b / c": successes on the grounds in
    order, out of the row's trials per cell; the paper's are 20), and the average rate."""
    rocks = [r.split(":", 1)[1].replace("no", "No. ") if r.startswith("paper:") else r for r in st.rocks]
    lines = ["| method | trials per cell | " + " | ".join(rocks) + " | average |",
             "|---|---|" + "---|" * (len(rocks) + 1)]
    for method, entry in table.items():
        cells = [" / ".join(str(entry["rocks"][r][g][0]) for g in st.grounds) for r in st.rocks]
        trials = entry["rocks"][st.rocks[0]][st.grounds[0]][1]
        lines.append(f"| {method} | {trials} | " + " | ".join(cells) + f" | {entry['rate']:.1%} |")
    return "\n".join(lines)


def draw(st: TableSettings, table: dict, path: Path) -> None:
    """One heat map per method: rocks x grounds, the success rate of each cell."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(table), figsize=(1.5 + 4.5 * len(table), 3.6), squeeze=False, sharey=True,
                             layout="constrained")
    for ax, (method, entry) in zip(axes[0], table.items(), strict=True):
        rates = np.array([[entry["rocks"][r][g][0] / entry["rocks"][r][g][1] for r in st.rocks] for g in st.grounds])
        im = ax.imshow(rates, vmin=0, vmax=1, cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(st.rocks)), [r.split(":")[-1] for r in st.rocks], rotation=45)
        ax.set_yticks(range(len(st.grounds)), [g.replace("_", " ") for g in st.grounds])
        ax.set_title(f"{method}: {entry['rate']:.1%}")
        for (gi, ri), v in np.ndenumerate(rates):
            ax.text(ri, gi, f"{v:.2f}", ha="center", va="center", fontsize=7, color="w" if v < 0.6 else "k")
    fig.colorbar(im, ax=axes[0].tolist(), label="success")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(st: TableSettings, result: dict, out_dir: Path, command: str) -> Path:
    """``out_dir/README.md``, ``table.png`` and the results' JSON."""
    from prpd_core.provenance import git_commit

    draw(st, result["table"], out_dir / "table.png")
    angles = ", ".join(f"{a}°" for a in RIG_ANGLES_DEG)
    policies = "\n".join(["| method | policy file | successes over every cell |", "|---|---|---|"] + [
        f"| {m} | `{p}` | {k} / {n} ({k / n:.1%}) |" for m in st.methods
        for p, (k, n) in result["table"][m]["policies"].items()])
    text = [
        "# The paper's real-rock table, in simulation", "",
        "Each cell: the successes of a method's policies x 4 rock positions "
        f"({angles} on a 100 mm circle around the bucket's start, the rig protocol's) on the grounds "
        f"{' / '.join(st.grounds)}, in that order. Batched environment, {st.backend}, Δ{st.resolution:g}, "
        f"{st.dr} DR, seed {st.seed}, every rock {st.rock_mass:g} kg (± the DR's 20 %): "
        "`prpd_core/experiments/real_rock_table.py` says why.", "",
        markdown(st, result["table"]), "",
        f"The paper, on the real rig: PRPD {PAPER_OURS['with DR']:.1%} with DR, "
        f"{PAPER_OURS['without DR']:.1%} without.", "",
        "![table](table.png)", "", "## Policies", "", policies, "", "## Command", "",
        f"`{command}` (commit {git_commit()[:12]}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}); the "
        "trials of every cell are in `results.json`.", ""]
    path = out_dir / "README.md"
    path.write_text("\n".join(text))
    return path

