# Issue 20's bar: each off-policy learner reaches a non-trivial success at Δ70 on excavation within a stated
# CPU budget. Each learner (and PPO for reference) at fixed Δ70 on configs/prpd_cpu.yaml, one seed, with the
# budget stated here: 30 minutes of training on the 2-core machine (max_wall_s 1800), or the final target
# 0.95 if sooner. The off-policy update settings are time_vs_samples' (4 gradient steps of 512 per vectorised
# step). "Non-trivial" is read as a deterministic success at Δ70 above the untrained policy's (0 here) with a
# 95 % interval that excludes 0.1, over 100 paper-DR episodes. 8 runs of at most 0.5 h, about 4 h of the
# machine, evaluations included.
# SAC with the SAC paper's target entropy (-1 per action) scored 0/100: its temperature fell from 1 to 5e-4 in
# 55 iterations, the actor's std from 0.9 to 0.3 and its actions saturated, and no rock rose for 50 iterations
# (docs/decisions.md). `sac_h05` is the same run with the target at +0.5 per action, which holds the std near
# the 0.5 at which PPO learned. `sac_t1e-3` starts the temperature at 1e-3, where the -1 run's fell by iteration
# 40-60, when its rewards began (the first 55 iterations, 12 of its 30 minutes, went to that descent); it
# climbed as PPO did (training success 0.1-0.17 by iterations 70-90), so E-SAC, TQC and REDQ start there too.
# In 30 minutes only PPO (0.85) and SAC from 1e-3 (0.25) met the bar: E-SAC 0.03, TQC 0.02, REDQ 0.00 and IQL
# 0.00 (docs/decisions.md). The ensembles' updates cost 2.2-3.7x SAC's, so they trained 48-78 iterations where
# SAC trained 144; IQL trained as many but 10x slower per sample. Their budget is therefore the CPU config's own,
# 2 h of training (max_wall_s 7200). Their 30-minute checkpoints and replays lived only in `runs/` and went with
# the machine on 2026-12-23, so `run` trains the four from iteration 0: ≈ 2 h each, ≈ 8 h in all. The 30-minute
# results stay in docs/decisions.md, in git history (commit b842e83: data/ and README.md) and in the new start's
# run_info.json record (`previous_summary`).
description: each learner at fixed Δ70 within 30 minutes of training (2 h for E-SAC, TQC, REDQ and IQL), one seed, success at Δ70
paper: "issue 20's excavation bar (no paper figure)"
base: configs/prpd_cpu.yaml
overlay:
  schedule: {mode: fixed, fixed_resolution: 70, final_test: evaluation, max_wall_s: 1800}
  offpolicy: {updates_per_step: 4.0, batch_size: 512}
seeds: [0]
runs:
  ppo: {label: PPO}
  sac: {label: "SAC (target entropy -1/action)", overlay: {policy: {algo: sac}}}
  sac_h05: {label: "SAC (target entropy +0.5/action)",
            overlay: {policy: {algo: sac}, offpolicy: {target_entropy_per_action: 0.5}}}
  sac_t1e-3: {label: "SAC (initial temperature 1e-3)", overlay: {policy: {algo: sac}, offpolicy: {init_temperature: 0.001}}}
  esac: {label: "E-SAC (initial temperature 1e-3, 2 h)",
        overlay: {policy: {algo: esac}, offpolicy: {init_temperature: 0.001}, schedule: {max_wall_s: 7200}}}
  tqc: {label: "TQC (initial temperature 1e-3, 2 h)",
       overlay: {policy: {algo: tqc}, offpolicy: {init_temperature: 0.001}, schedule: {max_wall_s: 7200}}}
  redq: {label: "REDQ (initial temperature 1e-3, 2 h)",
        overlay: {policy: {algo: redq}, offpolicy: {init_temperature: 0.001}, schedule: {max_wall_s: 7200}}}
  iql: {label: "IQL (2 h)", overlay: {policy: {algo: iql}, offpolicy: {iql_beta: 100.0}, schedule: {max_wall_s: 7200}}}
evaluations:
  - {resolution: 70, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, iterations, samples, wall_h, milestones, throughput, evaluations]
  milestones: {levels: [0.05, 0.1], window: 10}   # training success at Δ70, mean over 10 iterations
  figure: learning_time
