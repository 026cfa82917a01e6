seed: 0
torch_threads: 1
env:
  task: excavation
  num_envs: 64
  dr_profile: paper
  backend: newton
  device: cpu
  workers: 2
  options:
    episode_steps: 128
    reward_floor: 0.0
    held_bonus: 0.0
    seat_offset_penalty: 0.0
    bucket:
      tine_length: 0.12
      tine_width: 0.008
      tine_thickness: 0.006
      tine_count: 7
      width: 0.16
      plate_height: 0.08
      plate_thickness: 0.006
    rock: random
    rock_density: 0.0
    rock_mass: 0.0
    ground: silica_sand
    bucket_starts: []
schedule:
  mode: prpd
  ladder:
  - 70.0
  - 60.0
  - 50.0
  - 40.0
  - 30.0
  middle_target: 0.9
  final_target: 0.95
  fixed_resolution: null
  max_iterations: 1000
  max_samples: 0
  max_wall_s: 7200.0
  final_test: evaluation
  final_test_episodes: 100
  auto_interval: true
  probe_episodes: 32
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
  algo: ppo
  arch: mlp
  hidden:
  - 256
  - 128
  - 64
  lstm_size: 64
  activation: elu
  init_std: 1.0
  obs_history: 1
offpolicy:
  buffer_size: 1000000
  batch_size: 512
  updates_per_step: 1.0
  actor_lr: 0.0003
  critic_lr: 0.0003
  temperature_lr: 0.0003
  init_temperature: 1.0
  target_entropy_per_action: -1.0
  tau: 0.005
  critic_hidden:
  - 256
  - 256
  num_critics: 0
  redq_subset: 2
  tqc_quantiles: 25
  tqc_drop: 2
  esac_mask: 0.5
  iql_expectile: 0.7
  iql_beta: 3.0
  update_threads: 0
  replay_old_weight: 1.0
warm_start:
  checkpoint: null
  std: null
log:
  checkpoint_interval: 5
  eval_interval: 40
  eval_episodes: 100
  eval_num_envs: 50
  eval_resolution: null
  tensorboard: true
  progress: true
