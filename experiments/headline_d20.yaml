# The issue's headline on the finest CPU ladder that `prpd sim check` passes: Δ20 (docs/benchmarks.md,
# "Physical checks": scoop 0.953 at Δ20, 0.828 at Δ10). PRPD on 70 -> 50 -> 30 -> 20 against PPO at fixed
# Δ20, 5 seeds each, on configs/prpd_cpu.yaml. The budget is its 2 h of training (max_wall_s; its iteration
# cap of 1,000 is a backstop: learning_time's PRPD seed 0 stopped at the old cap of 400 iterations after
# 3,288 s). The final test is 100 deterministic episodes at
# Δ20 (schedule.final_test: evaluation). On the 70 -> 50 -> 30 ladder (learning_time) Δ30 costs only
# about 2x Δ70 per sample and fixed Δ30 kept pace with PRPD; Δ20 costs about 4x (benchmarks.md).
description: PRPD to Δ20 against fixed-Δ20 PPO, 5 seeds, time and samples to the final target
paper: "fig. learning_time (top: success against learning time), the headline ratio"
base: configs/prpd_cpu.yaml
overlay: {schedule: {final_test: evaluation, ladder: [70, 50, 30, 20]}}
seeds: [0, 1, 2, 3, 4]
runs:
  prpd: {label: PRPD}
  fixed20: {label: "Δ20", overlay: {schedule: {mode: fixed, fixed_resolution: 20}}}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, iterations, samples, wall_h, milestones, evaluations]
  milestones: {levels: [0.5, 0.9], window: 10}   # training success at Δ20, mean over 10 iterations
  figure: learning_time
  ratio: [fixed20, prpd]   # the headline: fixed Δ20 time and samples over PRPD's
