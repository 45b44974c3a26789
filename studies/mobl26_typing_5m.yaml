# mobl26's typing table's distance + bonus 30 trained to 5M instead of 3M, the rest as in
# paper_mobl26_typing.yaml (the desk, the table's practice, 10 phrases typed with two hands,
# 2 seeds): does more training bring its CER to the paper's 0.10? Its first 3M are the table's
# trainings step for step on the same CPU. A diagnostic outside the table (docs/benchmarks.md).
study: mobl26_typing_5m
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
  total_timesteps: 5000000
  eval_every: 250000
  checkpoint_every: 250000
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
