# Paper family "distance weight sensitivity" for choice_reaction: bonus 8, effort w=1.
study: choice_reaction_distance_sensitivity
task: choice_reaction
reward:
  bonus_weight: 8
  distance_kind: exponential
  distance_weight: [0, 0.125, 0.25, 0.5, 1, 8]
  effort_model: [zero, dc, ctc, jac, ejk]
  effort_weight: 1
seeds: 3
train:
  total_timesteps: 2000000
  eval_every: 100000
  checkpoint_every: 100000
