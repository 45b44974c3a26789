# Paper family "component combinations" for choice_reaction: bonus, distance (3 kinds) and effort
# (4 models + zero) on and off. Budget scaled to the compact arm model.
study: choice_reaction_components
task: choice_reaction
reward:
  bonus_weight: [0, 8]
  distance_kind: [absolute, squared, exponential]
  distance_weight: [0, 1]
  effort_model: [zero, dc, ctc, jac, ejk]
  effort_weight: 1
seeds: 3
train:
  total_timesteps: 2000000
  eval_every: 100000
  checkpoint_every: 100000
