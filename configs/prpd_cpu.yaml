# PRPD scaled for the 2-core CPU machine: a full run should reach its final target in about two hours.
#
# Ladder choice: 70 -> 50 -> 30 (ΔR = 20 mm), finest Δ30. Expected simulator cost with 64 envs
# (to be re-measured by the lead): ~2-4 ms per sample at Δ70 and ~10 ms at Δ30; Δ20 and finer cost
# several times more per sample (Newton at 64 envs: ~27 s per simulated second at Δ20, ~470 s at
# Δ10), so any rung finer than 30 would use the whole two-hour budget on its own. One iteration is
# 64 envs x 128 steps = 8,192 samples: ~25 s at Δ70, ~80 s at Δ30. Two hours therefore buy about
# 150 iterations at Δ70 plus some 30 at Δ50 and 25 at Δ30 -- PRPD's point is exactly that most of the
# learning happens where samples are cheap. ΔR = 20 is coarser than the paper's 10 (the paper found
# 10 or less equally good, and coarse intervals up to ~1.5x more samples), but each rung costs a
# fixed overhead of iterations to re-reach the target, and three rungs fit the budget better than five.
# Middle target 0.9 (the paper's ablation: lower middle targets cost more samples later); final 0.95.
# Network: MLP (cheaper updates on CPU; set policy.arch: lstm for the paper's recurrent network).
# K = 8 minibatches x 5 epochs of 1,024 samples: the update takes ~1 s against ~25-80 s of simulation.
seed: 0
torch_threads: 1           # the simulator uses the other core
env:
  task: excavation
  num_envs: 64
  dr_profile: paper
  backend: newton
  device: cpu
schedule:
  mode: prpd
  ladder: [70, 50, 30]
  middle_target: 0.9
  final_target: 0.95
  max_iterations: 400
  max_wall_s: 9000         # hard stop at 2.5 h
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
log:
  checkpoint_interval: 5   # an iteration costs 25-80 s: lose at most ~6 minutes to a kill
  eval_interval: 40        # 100 episodes at Δ30 cost ~6 iterations of Δ70 simulation: ~13 % of the wall time
  eval_episodes: 100
  eval_num_envs: 50
  tensorboard: true
  progress: true
