# mobl26's typing table's distance + bonus 30 practised with the paper's trial and mistakes that
# cost time (`retry_after_mistake`: a wrong press leaves the target key as it is;
# `mistake_seconds` 1.0: each wrong press uses up 1 s of the key's 3 s), the rest as in
# paper_mobl26_typing.yaml (the desk, 5 keys an episode, rests up to 1 s, 3M steps, 10 phrases
# typed with two hands, 2 seeds). Under the table's practice a wrong press is free in training
# and the hand slides over the key tops pressing keys on its way; here it is not. A diagnostic
# outside the table (docs/benchmarks.md): does this practice bring the CER towards the paper's
# 0.10 within the table's budget?
study: mobl26_typing_mistake_time
task: typing
model: mobl26
task_kwargs:
  keys_per_episode: 5
  keyboard_jitter: 0.03
  stop_at_mistake: false
  rest_between_keys: 1.0
  desk: true   # without it mobl26's relaxed hand swings under the keyboard (docs/benchmarks.md)
  retry_after_mistake: true
  mistake_seconds: 1.0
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
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
