# Fine-tuning stage after configs/prpd_cpu.yaml: fixed Δ30, warm-started from that run's checkpoint with
# the exploration std lowered to 0.3 (the run ends at 0.39-0.76 per action; docs/prpd.md "Fine-tuning").
#
# Why: the PRPD run's deterministic success at Δ30 plateaued near 0.85 for ~200 iterations while its
# stochastic training success stayed 5-10 points lower. With a smaller std the rollouts are closer to
# the deterministic policy that is evaluated and deployed, so PPO's updates improve that policy rather
# than a noisier one. Everything else is the CPU run's config; the counters start at 0 and run_info.json
# records the source checkpoint's iteration, samples, compute time and sha256 so totals can be summed.
#
#   prpd train --config configs/prpd_cpu_finetune.yaml --out runs/NAME   # after a prpd_cpu.yaml run in runs/cpu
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
warm_start:
  checkpoint: runs/cpu/checkpoint.pt   # a finished (or budget-stopped) prpd_cpu.yaml run
  std: 0.3
log:
  checkpoint_interval: 5   # an iteration costs 25-80 s: lose at most ~6 minutes to a kill
  eval_interval: 20        # 100 episodes at Δ30: ~70 s against ~20 x 40 s of training
  eval_episodes: 100
  eval_num_envs: 50
  tensorboard: true
  progress: true
