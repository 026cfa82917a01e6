# Paper, "Impact of Loss Term Balancing in PRPD" (fig. divide-partition, panel d): the weights of the
# distillation loss c3 and of the Q loss c4 (eq. 10), one at a time around the paper's c3 = 0.5, c4 = 1
# (ablation_baseline's PRPD runs, the first group: each panel varies one weight and keeps the other there).
# c3 acts from the first shift on; c4 from the first update, through the gradient-norm clip that the actor
# shares with Q (docs/prpd.md, "Q"), so the c4 arms part from their baseline at Δ70 already. The c3 runs that
# start after this change fork from their seed's baseline at its first shift (`fork`, prpd_core/rl/fork.py).
description: loss weights c3 (distillation) 0.1, 0.5, 2 and c4 (Q) 0.25, 1, 4
paper: "fig. divide-partition (d: samples and time to the final target against c3 and c4)"
base: configs/prpd_cpu.yaml
# the final test (schedule.final_test): 100 deterministic episodes at Δ30 confirm the training success
overlay: {schedule: {final_test: evaluation}}
seeds: [0, 1, 2]
runs:
  paper: {from: ablation_baseline/prpd, seeds: [0, 1, 2], label: "c3 = 0.5, c4 = 1"}
  c3_0p1: {label: "c3 = 0.1", overlay: {transfer: {c3: 0.1}}, fork: ablation_baseline/prpd}
  c3_2: {label: "c3 = 2", overlay: {transfer: {c3: 2.0}}, fork: ablation_baseline/prpd}
  c4_0p25: {label: "c4 = 0.25", overlay: {transfer: {c4: 0.25}}}
  c4_4: {label: "c4 = 4", overlay: {transfer: {c4: 4.0}}}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, samples, wall_h, wall_h_pooled, evaluations]
  figure: sweep
  sweep: [transfer.c3, transfer.c4]
