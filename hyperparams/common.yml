# Settings every algorithm shares on an env: the training-stability protocol (eadrl compare). Algorithm files
# (eadrl.yml, td3.yml, ...) may add their own settings but may not change these (eadrl/evaluation/compare.py
# refuses it), so every algorithm gets the same networks, learning rate, batch, replay and exploration noise.
# Keys are stable-baselines3 arguments, except noise_std: the std of the Gaussian action noise of the TD3 family
# (SAC explores by its entropy term and ignores it). eval_every / eval_episodes: the protocol's evaluation.
default: &default
  learning_rate: 1.0e-3
  buffer_size: 200000
  learning_starts: 1000
  batch_size: 128
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: {net_arch: [64, 64]}
  noise_std: 0.1
  eval_every: 1000
  eval_episodes: 10

Pendulum-v1: *default
eadrl/SeaEncounter-v0: *default
eadrl/SeaImazu-v0: *default
eadrl/RoadHighway-v0:
  <<: *default
  eval_every: 2000
  eval_episodes: 5
eadrl/RoadBends-v0:
  <<: *default
  eval_every: 2000
  eval_episodes: 5
eadrl/RoadAdverse-v0:  # evaluation episodes take ~1,000 steps (~5 s each on libsumo): fewer evaluations
  <<: *default
  eval_every: 3000
  eval_episodes: 5
sea-parallel:
  <<: *default
  eval_every: 5000
  eval_episodes: 5
