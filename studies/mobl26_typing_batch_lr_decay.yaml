# mobl26's typing table's distance + bonus 30 with both of PPO's steadier-step settings at once:
# minibatches of 1024 instead of 256 (40 gradient steps an update instead of 160) and the learning
# rate falling linearly from 3e-4 to 0 over the 3M steps, PPO's settings otherwise mobl26's, the
# rest as in paper_mobl26_typing.yaml (the desk, 5 keys an episode, rests up to 1 s, 3M steps, 10
# phrases typed with two hands, 2 seeds, the same seeding). Each alone moved the policy less per
# update (approximate KL 0.015-0.043 with minibatch 1024) without better typing at 3M (CER 0.715
# and 0.873, seed 0); together, late updates are both small and few.
# A diagnostic outside the table, the issue's per-task PPO route (docs/benchmarks.md).
study: mobl26_typing_batch_lr_decay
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
  learning_rate_schedule: linear
  hyperparameters: {batch_size: 1024}
evaluation:
  episodes: 10
  task_kwargs: {phrase: true, hands: 2, keyboard_jitter: 0}
objective: success_rate   # characters typed right; paper_tables.py reads the CER
