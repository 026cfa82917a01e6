# Fine-tuning stage with an observation history: the fine-tuned CPU policy's MLP, widened to see its last
# 4 observations (newest first), trained on at fixed Δ30 with the exploration std at 0.3.
#
# Why: the failures of the memoryless policy follow the per-step observation noise of the paper's DR
# (rock position +-25 mm per axis, the rock-in-bucket flag flipped with probability 0.2 per step):
# with that noise switched off the same weights scored 89/100 against 81/100 (docs/prpd.md). Four
# consecutive observations let the network average the noise and out-vote a flipped flag. The added
# frames start with zero input weights (prpd_core.rl.history.widen_history), so iteration 0 acts exactly
# like the source policy; run_info.json records the source and its obs_history.
#
#   prpd train --config configs/prpd_cpu_history.yaml --out runs/NAME   # after a prpd_cpu_finetune.yaml run in runs/finetune
seed: 0
torch_threads: 1           # the learner's update; the simulator's workers wait meanwhile
env:
  task: excavation
  num_envs: 64
  dr_profile: paper
  backend: newton
  device: cpu
  workers: 0               # simulator processes, 0 = one per core (docs/decisions.md, sharded environments)
schedule:
  mode: fixed
  fixed_resolution: 30
  ladder: [70, 50, 30]
  middle_target: 0.9
  final_target: 0.95
  max_iterations: 200
  max_wall_s: 7200         # 2 h
ppo:
  num_steps: 128
  num_epochs: 5
  num_mini_batches: 8
  gamma: 0.99
  lam: 0.95
  clip: 0.2
  value_coef: 1.0
  entropy_coef: 0.0
  learning_rate: 3.0e-4
  lr_schedule: adaptive
  desired_kl: 0.01
  max_grad_norm: 1.0
transfer:
  alpha: opt
  alpha0: 2.0
  c3: 0.5
  c4: 1.0
  kl_samples: 4
  q_samples: 4
  q_hidden: [128, 128]
policy:
  arch: mlp
  hidden: [256, 128, 64]
  activation: elu
  init_std: 1.0
  obs_history: 4          # the last 4 observations (0.4 s), newest first: prpd_core/rl/history.py
warm_start:
  checkpoint: runs/finetune/checkpoint.pt   # a prpd_cpu_finetune.yaml run (or any obs_history-1 run)
  std: 0.3
log:
  checkpoint_interval: 5   # an iteration costs 25-80 s: lose at most ~6 minutes to a kill
  eval_interval: 20        # 100 episodes at Δ30: ~70 s against ~20 x 40 s of training
  eval_episodes: 100
  eval_num_envs: 50
  tensorboard: true
  progress: true
