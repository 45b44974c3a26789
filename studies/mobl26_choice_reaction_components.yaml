# Paper family "component combinations" for choice_reaction on the MoBL-class arm (mobl26, 26 muscles):
# bonus and distance (3 kinds) on and off, no effort; 3 seeds. Budget: what
# benchmarks/learn_core_tasks.py --model mobl26 needs for bonus 8 + exponential distance 1
# (see the README's model comparison); about 1,000-1,500 steps/s per core.
study: mobl26_choice_reaction_components
task: choice_reaction
model: mobl26
reward:
  bonus_weight: [0, 8]
  distance_kind: [absolute, squared, exponential]
  distance_weight: [0, 1]
  effort_model: zero
  effort_weight: 0
seeds: 3
train:
  total_timesteps: 10000000
  eval_every: 250000
  checkpoint_every: 250000
