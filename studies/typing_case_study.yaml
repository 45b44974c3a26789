# The paper's keyboard-typing case study: distance + bonus (w_bonus = 30), + DC effort,
# distance only, bonus only (and the no-reward control, in the grid). The right hand trains on
# its half of the keyboard, 5 keys in a row per episode (going on after a mistake, as phrase
# typing does, and resting up to 1 s between keys, as the idle hand does) on a keyboard shifted
# by up to 3 cm (as benchmarks/learn_case_studies.py); the evaluation types phrases of the fixed
# evaluation set with both hands (the left one mirrored) and reports the CER.
study: typing_case_study
task: typing
model: arm
task_kwargs:
  keys_per_episode: 5
  keyboard_jitter: 0.03
  stop_at_mistake: false
  rest_between_keys: 1.0
reward:
  bonus_weight: [0, 30]
  distance_kind: exponential
  distance_weight: [0, 1]
  effort_model: [zero, dc]
  effort_weight: 1
seeds: 3
train:
  total_timesteps: 2000000
  n_envs: 16
  eval_every: 250000
  checkpoint_every: 250000
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; `sweeper report` also plots the CER
