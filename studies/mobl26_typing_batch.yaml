# mobl26's typing table's distance + bonus 30 with PPO's minibatch 1024 instead of 256: each
# update of 32 envs x 128 steps takes 4 minibatches instead of 16 (40 gradient steps over its 10
# epochs instead of 160), PPO's settings otherwise mobl26's, the rest as in paper_mobl26_typing.yaml
# (the desk, 5 keys an episode, rests up to 1 s, 3M steps, 10 phrases typed with two hands, 2
# seeds, the same seeding). Under 256 a typing update moves the policy far (approximate KL
# 0.05-0.07, clip fraction 0.4-0.5 from 250k on, seed 0), where fine aiming needs small steps.
# A diagnostic outside the table, the issue's per-task PPO route (docs/benchmarks.md).
study: mobl26_typing_batch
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
  total_timesteps: 3000000
  eval_every: 250000
  checkpoint_every: 250000
  hyperparameters: {batch_size: 1024}
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
