# Paper, "Tradeoff between Time-Efficiency and Sample-Efficiency" (fig. compare_method): every learner with PRPD
# and at the fixed finest Δ, success against wall time and samples. On the CPU ladder 70 -> 50 -> 30 of
# configs/prpd_cpu.yaml (finest Δ30; the paper's is Δ10) with its budget (2 h of training).
# PPO's two arms are learning_time's runs (the same folders). The off-policy learners (prpd_core/rl/offpolicy)
# take 4 gradient steps of 512 per vectorised step: 512 per iteration of 8,192 samples (1/16 per sample); the
# update costs 9 s an iteration for SAC and 19 s for E-SAC at Δ70, against 3 s of simulation (offpolicy_d70's
# throughput columns). REDQ's paper ratio (20 per sample) would starve the simulator here. IQL's beta is 100 as
# on the toy task, where its paper's 3 and 30 did not learn in 40 iterations (small rewards per step: small
# advantages); at fixed Δ70 it scored 0/100 in 30 minutes (reward per step 0.005 m at the end, PPO's 0.05).
# The SAC family (SAC, E-SAC, TQC, REDQ) starts its temperature at 1e-3: from the default 1.0, SAC at fixed Δ70
# spent 12 of its first 30 minutes annealing it before any reward showed and scored 0/100, from 1e-3 it scored
# 25/100 (offpolicy_d70, docs/decisions.md). IQL has no temperature. Not run yet; its cost is in
# docs/experiments/README.md (30 new runs of about 2 h each: ≈ 60 h of the 2-core machine, ≈ 20 h a seed).
description: PPO and five off-policy learners, each with PRPD and at fixed Δ30, success against time and samples
paper: "fig. compare_method (PRPD against the finest fixed Δ for PPO, SAC, E-SAC, IQL, REDQ, TQC)"
base: configs/prpd_cpu.yaml
overlay:
  schedule: {final_test: evaluation}
  offpolicy: {updates_per_step: 4.0, batch_size: 512, init_temperature: 0.001}
seeds: [0, 1, 2]
runs:
  ppo_prpd: {label: "PPO PRPD", from: learning_time/prpd, seeds: [0, 1, 2]}
  ppo_fixed30: {label: "PPO Δ30", from: learning_time/fixed30, seeds: [0, 1, 2]}
  sac_prpd: {label: "SAC PRPD", overlay: {policy: {algo: sac}}}
  sac_fixed30: {label: "SAC Δ30", overlay: {policy: {algo: sac}, schedule: {mode: fixed, fixed_resolution: 30}}}
  esac_prpd: {label: "E-SAC PRPD", overlay: {policy: {algo: esac}}}
  esac_fixed30: {label: "E-SAC Δ30", overlay: {policy: {algo: esac}, schedule: {mode: fixed, fixed_resolution: 30}}}
  tqc_prpd: {label: "TQC PRPD", overlay: {policy: {algo: tqc}}}
  tqc_fixed30: {label: "TQC Δ30", overlay: {policy: {algo: tqc}, schedule: {mode: fixed, fixed_resolution: 30}}}
  redq_prpd: {label: "REDQ PRPD", overlay: {policy: {algo: redq}}}
  redq_fixed30: {label: "REDQ Δ30", overlay: {policy: {algo: redq}, schedule: {mode: fixed, fixed_resolution: 30}}}
  iql_prpd: {label: "IQL PRPD", overlay: {policy: {algo: iql}, offpolicy: {iql_beta: 100.0}}}
  iql_fixed30: {label: "IQL Δ30", overlay: {policy: {algo: iql}, offpolicy: {iql_beta: 100.0},
                                          schedule: {mode: fixed, fixed_resolution: 30}}}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, iterations, samples, wall_h, milestones, throughput, evaluations]
  milestones: {levels: [0.1, 0.25, 0.5], window: 10}   # training success at Δ30, mean over 10 iterations
  figure: learning_time
