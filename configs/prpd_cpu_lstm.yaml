# PRPD on the CPU with the paper's recurrent network: configs/prpd_cpu.yaml with policy.arch lstm.
#
# Why: the MLP run plateaued at 0.79-0.86 deterministic success at Δ30 (docs/prpd.md). The observation
# is noisy per step: the rock's xy carries uniform noise up to ±25 mm, and the rock-in-bucket flag is
# wrong 20 % of the time under the paper's DR. A memoryless policy cannot average either. Removing that
# noise raised the MLP policy from 102/128 to 112/128 at Δ30 without retraining. The fork's width
# leaves ±60 mm for the rock.
# Cost: one LSTM update (128 units, heads [256, 128], 8 minibatches of 8 envs x 128 steps, 5 epochs)
# took 2.0-2.3 s against the MLP's 1.9 s, measured with both cores busy; simulation is 10-45 s per
# iteration, so the network is not what the run pays for.
# Everything else, and the reasoning for the ladder and batch, is as in configs/prpd_cpu.yaml.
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
  mode: prpd
  ladder: [70, 50, 30]
  middle_target: 0.9
  final_target: 0.95
  max_iterations: 400
  max_wall_s: 7200         # the bar: the final target within about two hours on this machine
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
  arch: lstm
  lstm_size: 128
  hidden: [256, 128]
  activation: elu
  init_std: 1.0
log:
  checkpoint_interval: 5   # an iteration costs 25-80 s: lose at most ~6 minutes to a kill
  eval_interval: 40        # 100 episodes at Δ30 cost ~6 iterations of Δ70 simulation: ~13 % of the wall time
  eval_episodes: 100
  eval_num_envs: 50
  tensorboard: true
  progress: true
