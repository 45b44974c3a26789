# mobl26's typing table's distance + bonus 30 with PPO's discount raised from 0.99 to 0.998, the
# rest as in paper_mobl26_typing.yaml (the desk, 5 keys an episode, rests up to 1 s, 3M steps, 10
# phrases typed with two hands, 2 seeds, the same seeding). A practice episode is 5 keys of up to
# 3 s (60 steps) each, and a press, right or wrong, moves on to the next key: under gamma 0.99
# (a horizon of ~100 steps, about one key) a quick wrong press that brings the next bonuses
# sooner is worth about as much as a slow right one, and a hard key (the space bar) is cheaper
# skipped. 0.998 (~500 steps, the whole episode) leaves only whether a press is right. A
# diagnostic outside the table, the issue's per-task PPO route (docs/benchmarks.md).
study: mobl26_typing_gamma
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
  hyperparameters: {gamma: 0.998}
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
