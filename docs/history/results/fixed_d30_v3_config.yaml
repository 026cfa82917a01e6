seed: 0
torch_threads: 1
env:
  task: excavation
  num_envs: 64
  dr_profile: paper
  backend: newton
  device: cpu
  params: {}
schedule:
  mode: fixed
  ladder:
  - 70.0
  - 50.0
  - 30.0
  middle_target: 0.9
  final_target: 0.95
  fixed_resolution: 30.0
  max_iterations: 450
  max_samples: 0
  max_wall_s: 13000.0
ppo:
  num_steps: 128
  num_epochs: 5
  num_mini_batches: 8
  gamma: 0.99
  lam: 0.95
  clip: 0.2
  value_coef: 1.0
  value_clip: true
  entropy_coef: 0.0
  learning_rate: 0.0003
  lr_schedule: adaptive
  desired_kl: 0.01
  max_grad_norm: 1.0
  bootstrap_time_outs: true
  normalize_advantages: true
transfer:
  alpha: opt
  alpha0: 2.0
  c3: 0.5
  c4: 1.0
  kl_samples: 4
  q_samples: 4
  q_hidden:
  - 128
  - 128
policy:
  arch: mlp
  hidden:
  - 256
  - 128
  - 64
  lstm_size: 64
  activation: elu
  init_std: 1.0
log:
  checkpoint_interval: 5
  eval_interval: 0
  eval_episodes: 100
  eval_num_envs: 50
  tensorboard: true
  progress: true
