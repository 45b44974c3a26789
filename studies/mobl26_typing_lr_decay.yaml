# mobl26's typing table's distance + bonus 30 with PPO's learning rate falling linearly from 3e-4
# to 0 over the 3M steps instead of staying at 3e-4, PPO's settings otherwise mobl26's, the rest as
# in paper_mobl26_typing.yaml (the desk, 5 keys an episode, rests up to 1 s, 3M steps, 10 phrases
# typed with two hands, 2 seeds, the same seeding). The table's policies come within a key radius of
# the target and press its neighbour; a falling step size lets the late updates settle the aiming.
# A diagnostic outside the table, the issue's per-task PPO route (docs/benchmarks.md).
study: mobl26_typing_lr_decay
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
  learning_rate_schedule: linear
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
