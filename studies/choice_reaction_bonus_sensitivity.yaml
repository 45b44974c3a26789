# Paper family "bonus weight sensitivity" for choice_reaction: exponential distance (w=1), effort w=1.
study: choice_reaction_bonus_sensitivity
task: choice_reaction
reward:
  bonus_weight: [0, 0.25, 0.5, 8, 50, 100]
  distance_kind: exponential
  distance_weight: 1
  effort_model: [zero, dc, ctc, jac, ejk]
  effort_weight: 1
seeds: 3
train:
  total_timesteps: 2000000
  eval_every: 100000
  checkpoint_every: 100000
