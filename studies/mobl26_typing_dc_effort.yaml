# mobl26's typing table's distance + bonus 30 with the paper's DC effort at weight 1 (its typing
# case study's fourth agent, CER below 0.20 in the paper; mobl26's DC coefficient is calibrated to
# the paper's scale, envs/model_declarations.py), the rest as in paper_mobl26_typing.yaml (the
# desk, 5 keys an episode, rests up to 1 s, 3M steps, 10 phrases typed with two hands, 2 seeds).
# Under the table's reward the hand taps quickly near the target and presses keys on its way; an
# effort cost makes every excitation cost something. A diagnostic outside the table
# (docs/benchmarks.md): does it bring the CER towards the paper's 0.10 within the table's budget?
study: mobl26_typing_dc_effort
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
  effort_model: dc
  effort_weight: 1
seeds: 2
train:
  total_timesteps: 3000000
  eval_every: 250000
  checkpoint_every: 250000
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
