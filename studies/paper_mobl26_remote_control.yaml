# The paper's remote-control case study on the MoBL-class arm mobl26 (5 DoF, 26 muscles): distance
# + bonus (w_bonus 1, earned every step the car is parked), bonus only, distance only. 2 seeds;
# one budget and the model's PPO defaults for every configuration. Run and collected by
# benchmarks/paper_tables.py (docs/benchmarks.md, "The paper's tables"). The gamepad sits 6 cm
# towards the midline and 15 cm higher than by default, at chest height: at the default place
# mobl26's fingertip meets the knob from beyond in every episode and learns one push of the two
# (success 0.5 and 0.3 at 5M); here it meets it from every side and learns both (success 1.0 at
# 1.25M and 1M steps, learn_case_studies_mobl26.json). Budget 1.5M: the slower seed's + 250k.
study: paper_mobl26_remote_control
task: remote_control
model: mobl26
task_kwargs:
  gamepad_offset: [0, 0.06, 0.15]
reward:
  bonus_weight: [1, 0]
  distance_kind: exponential
  distance_weight: [1, 0]
  effort_model: zero
  effort_weight: 0
exclude:
  - {bonus_weight: 0, distance_weight: 0}   # neither term
seeds: 2
train:
  total_timesteps: 1500000
  eval_every: 250000
  checkpoint_every: 250000
evaluation:
  episodes: 10
