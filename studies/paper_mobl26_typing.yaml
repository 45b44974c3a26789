# The paper's typing case study on the MoBL-class arm mobl26 (5 DoF, 26 muscles): distance + bonus
# (w_bonus 30), distance only, bonus only. The right hand trains on its half of the keyboard (5
# keys per episode, resting up to 1 s between keys, the keyboard shifted by up to 3 cm); the
# evaluation types the fixed phrases with both hands, the left one mirrored, as the paper did. 2
# seeds; one budget and the model's PPO defaults for every configuration. Run and collected by
# benchmarks/paper_tables.py (docs/benchmarks.md, "The paper's tables").
study: paper_mobl26_typing
task: typing
model: mobl26
task_kwargs:
  keys_per_episode: 5
  keyboard_jitter: 0.03
  stop_at_mistake: false
  rest_between_keys: 1.0
  desk: true   # without it mobl26's relaxed hand swings under the keyboard (docs/benchmarks.md)
reward:
  bonus_weight: [0, 30]
  distance_kind: exponential
  distance_weight: [0, 1]
  effort_model: zero
  effort_weight: 0
exclude:
  - {bonus_weight: 0, distance_weight: 0}   # neither term
seeds: 2
train:
  total_timesteps: 3000000
  eval_every: 250000
  checkpoint_every: 250000
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
