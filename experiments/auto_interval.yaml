# The paper's future work ("the scheduler picks the next Δ itself"): schedule.auto_interval on the fine ladder
# 70 -> 60 -> 50 -> 40 -> 30. At each shift the current policy is probed with 32 deterministic episodes on
# each finer rung in turn; the next rung is the first it does not master yet (below the middle target), so
# rungs it already masters cost only their probe. Compared with the fixed intervals ΔR = 10 (the same
# ladder, every rung trained) and ΔR = 20 (the CPU ladder), 3 seeds each; time to the final target counts
# the probes. Runs: docs/experiments/README.md.
description: the scheduler picks the next Δ by probing the finer rungs, against fixed ΔR 10 and 20
paper: "future work (conclusion): resolution intervals chosen during learning"
base: configs/prpd_cpu.yaml
# the final test (schedule.final_test): 100 deterministic episodes at Δ30 confirm the training success
overlay: {schedule: {final_test: evaluation}}
seeds: [0, 1, 2]
runs:
  auto: {label: "auto ΔR", overlay: {schedule: {ladder: [70, 60, 50, 40, 30], auto_interval: true}}}
  dr10: {from: interval/dr10, seeds: [0, 1, 2], label: "ΔR = 10"}
  dr20: {from: ablation_baseline/prpd, seeds: [0, 1, 2], label: "ΔR = 20"}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, samples, wall_h, wall_h_pooled, rung_samples, evaluations]
  figure: rung_samples
