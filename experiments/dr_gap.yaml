# Issue 19's DR gap: the same PRPD config (configs/prpd_cpu.yaml) trained with the paper's DR (learning_time's
# PRPD runs) and without it (the nominal scene), each final policy evaluated at Δ30 under the paper's DR, on
# the nominal scene, in the other engine (PyBullet; under the paper's DR, and on its nominal scene, where the
# engine is the only change for the policy trained without DR), on the other two grounds, and on three of the
# paper's rocks, which no run trains on (it trains on random polycubes). The drop from "with DR" to "w/o DR" in each
# column sits beside the paper's real-rig figure: 88.1 % with DR, 51.7 % without.
description: PRPD trained with and without DR, each evaluated under the paper's DR, in PyBullet, on the three grounds and on unseen rocks
paper: "table real-rock (PRPD: 88.1 % with DR, 51.7 % without, on the real rig)"
base: configs/prpd_cpu.yaml
overlay: {schedule: {final_test: evaluation}}
seeds: [0, 1, 2]
runs:
  dr: {from: learning_time/prpd, seeds: [0, 1, 2], label: "with DR"}
  nodr: {label: "w/o DR", overlay: {env: {dr_profile: nominal}}}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
  - {resolution: finest, episodes: 100, dr: nominal, seed: 12345}
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345, backend: pybullet}
  - {resolution: finest, episodes: 100, dr: nominal, seed: 12345, backend: pybullet}   # the engine's shift alone
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345, ground: kinetic_sand}
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345, ground: plastic_pellets}
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345, rock: "paper:no2"}
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345, rock: "paper:no4"}
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345, rock: "paper:no7"}
report:
  table: [runs, reached, samples, wall_h, evaluations]
  figure: drop
  ratio: [nodr, dr]   # how much longer (or shorter) training without DR takes to its own target
  drop: {from: dr, to: nodr, paper: [0.881, 0.517]}   # per evaluation, beside the paper's real-rig rates
