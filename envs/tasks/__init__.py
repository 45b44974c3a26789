"""The HCI tasks of the paper, one module each: a `TaskSim` (batched core) and an `HCIEnv`
(gymnasium) whose classes carry the task's declaration (`envs.tasks.declarations`).

Nothing is imported here, so that the declarations load without MuJoCo.
"""
