# The headline with PRPD's ladder starting at Δ50 instead of Δ70 (issue 16, "Trainer robustness"). At Δ70 the
# rock is one 70 mm cube among 5-6 grains of 70 mm, and a fork curled on the workspace floor lifts it about 3x
# as far as at Δ20-30: a local optimum that held headline_d20's PRPD seed 0 for about 180 iterations and seeds
# 1 and 2 for 67-84 (docs/decisions.md, "Why seed 0 levers"). Δ50 pays the lever about half of Δ70's and costs
# about the same per sample at 64 envs (docs/benchmarks.md), so the coarse rung moves, not the method: the same
# config, reward, success test and final test as headline_d20. Fixed Δ20 is headline_d20's runs (its folders).
description: PRPD to Δ20 from Δ50 (ladder 50-30-20) against fixed-Δ20 PPO, 5 seeds, time and samples to the final target
paper: "fig. learning_time (top: success against learning time), the headline ratio on a second ladder"
base: configs/prpd_cpu.yaml
overlay: {schedule: {final_test: evaluation, ladder: [50, 30, 20]}}
seeds: [0, 1, 2, 3, 4]
runs:
  prpd50: {label: "PRPD from Δ50"}
  fixed20: {from: headline_d20/fixed20, label: "Δ20"}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, iterations, samples, wall_h, evaluations]
  figure: learning_time
  ratio: [fixed20, prpd50]   # fixed Δ20 time and samples over PRPD's from Δ50
