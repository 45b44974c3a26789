# mobl26's typing table's distance + bonus 30 with less exploration noise: log std -1.3 (a std of
# 0.27 in excitation) instead of mobl26's -1 (0.37), the network as mobl26's (128 x 128), the rest
# as in paper_mobl26_typing.yaml (the desk, 5 keys an episode, rests up to 1 s, 3M steps, 10
# phrases typed with two hands, 2 seeds, the same seeding). The table's policies come within a key
# radius of the target and press its neighbour; a smaller noise rewards finer aiming (-1.6 kept the
# hand off the keys by 500k). A diagnostic outside the table, the issue's per-task PPO route
# (docs/benchmarks.md).
study: mobl26_typing_lowstd
task: typing
model: mobl26
task_kwargs:
  keys_per_episode: 5
  keyboard_jitter: 0.03
  stop_at_mistake: false
  rest_between_keys: 1.0
  desk: true   # without it mobl26's relaxed hand swings under the keyboard (docs/benchmarks.md)
reward:
  bonus_weight: 30
  distance_kind: exponential
  distance_weight: 1
  effort_model: zero
  effort_weight: 0
seeds: 2
train:
  total_timesteps: 3000000
  eval_every: 250000
  checkpoint_every: 250000
  hyperparameters: {policy_kwargs: {net_arch: [128, 128], log_std_init: -1.3}}
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
