import pickle

import numpy as np
import pytest

import envs
from envs.errors import EnvConfigError
from envs.rewards import DISTANCE_KINDS, EFFORT_MODELS, RewardConfig
from envs.tasks.declarations import BUILTIN
from envs.tasks.records import path_diagnostics
from envs.vector import BatchedVecEnv

TASKS = list(BUILTIN)
TRIAL_TASKS = ["pointing", "tracking", "choice_reaction"]  # 10 trials of 4 s (tracking: none)


def rollout(env, steps, seed=0, action_seed=0):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    trace = [obs]
    infos = []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(
            rng.uniform(0, 0.4, env.action_space.shape)
        )
        trace.append(obs)
        infos.append((reward, info))
        if terminated or truncated:
            break
    return np.array(trace), infos


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("kind", DISTANCE_KINDS)
@pytest.mark.parametrize("effort", EFFORT_MODELS)
def test_reward_is_sum_of_terms_and_weights_are_applied(task, kind, effort):
    cfg = RewardConfig(
        bonus_weight=5,
        distance_kind=kind,
        distance_weight=2,
        effort_model=effort,
        effort_weight=0.5,
    )
    env = envs.make(task, reward=cfg)
    _, infos = rollout(env, 30)
    for reward, info in infos:
        assert reward == sum(info["reward_terms"].values())
        core = {k: info["reward_weights"][k] for k in ("bonus", "distance", "effort")}
        assert core == {"bonus": 5.0, "distance": 2.0, "effort": 0.5}
        assert set(info["reward_terms"]) == set(info["reward_weights"]) == set(info["reward_raw"])
        assert info["reward_terms"]["distance"] == -2.0 * info["reward_raw"]["distance"]
        assert info["reward_terms"]["effort"] == -0.5 * info["reward_raw"]["effort"]
    if effort != "zero":
        assert any(info["reward_raw"]["effort"] > 0 for _, info in infos)


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_episode(task):
    a, _ = rollout(envs.make(task), 60, seed=3)
    b, _ = rollout(envs.make(task), 60, seed=3)
    c, _ = rollout(envs.make(task), 60, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("task", TASKS)
def test_observations_fit_the_space_and_are_not_overwritten(task):
    env = envs.make(task)
    first, _ = env.reset(seed=0)
    kept = first.copy()
    obs, *_ = env.step(np.full(env.action_space.shape, 0.5))
    assert first.dtype == obs.dtype == np.float32
    assert first.shape == obs.shape == env.observation_space.shape
    np.testing.assert_array_equal(first, kept)  # the step wrote its observation elsewhere
    assert not np.array_equal(obs, first)


@pytest.mark.parametrize("task", TRIAL_TASKS)
def test_episode_end_reports_metrics_and_diagnostics(task):
    env = envs.make(task)
    _, infos = rollout(env, 2000)
    info = infos[-1][1]
    metrics = info["episode_metrics"]
    assert {"mean_distance", "time_inside"} <= set(metrics)
    if task != "tracking":
        assert metrics["success_rate"] == 0.0  # random excitations do not succeed
        assert metrics["completion_time"] == pytest.approx(4.0)
        assert len(info["episode_diagnostics"]["trials"]) == 10
    assert info["episode_diagnostics"]["movement"] > 0.0
    assert len(infos) == env.sim.episode_steps or task != "tracking"


def test_path_diagnostics_on_hand_made_paths():
    dt = 0.05
    t = np.arange(21) * dt
    # x = t^3: the jerk is 6 m/s^3 everywhere; the path is 1 m long, in 1 s
    cubic = np.stack([t**3, 0 * t, 0 * t], axis=1)
    inside = np.zeros(21, dtype=bool)
    inside[10:] = True
    d = path_diagnostics(cubic, inside, dt)
    assert d["jerk"] == pytest.approx(6.0)
    assert d["tremor"] == pytest.approx(6.0)
    assert d["movement"] == pytest.approx(1.0)
    # a straight line at constant speed has no jerk; tremor counts only the steps inside
    line = np.stack([t, t, 0 * t], axis=1)
    d = path_diagnostics(line, inside, dt)
    assert d["jerk"] == pytest.approx(0.0, abs=1e-9)
    assert d["movement"] == pytest.approx(np.sqrt(2))
    shake = line.copy()
    shake[15, 2] += 0.001  # one bump while inside
    assert path_diagnostics(shake, inside, dt)["tremor"] > 0.0
    assert path_diagnostics(shake, np.zeros(21, dtype=bool), dt)["tremor"] == 0.0
    # a frozen arm: no movement at all
    still = np.zeros((21, 3))
    assert path_diagnostics(still, inside, dt) == {"jerk": 0.0, "tremor": 0.0, "movement": 0.0}
    assert path_diagnostics(cubic[:2], inside[:2], dt)["jerk"] == 0.0  # too short for a jerk


def test_pointing_dwell_success_gives_bonus_once_and_next_target():
    env = envs.make("pointing", reward=RewardConfig(bonus_weight=8, distance_weight=0))
    env.reset(seed=0)
    sim = env.sim
    tip = sim.site_xpos[0, sim.proprioception.arm.end_effector].copy()
    sim.target[0] = tip  # put the target on the resting fingertip
    sim.radius[0] = 0.15
    bonuses = []
    for _ in range(sim.dwell_steps):
        _, reward, *_ = env.step(np.zeros(env.action_space.shape))
        bonuses.append(reward)
    assert bonuses[:-1] == [0.0] * (sim.dwell_steps - 1) and bonuses[-1] == 8.0
    assert sim.trials[0][0]["success"] and sim.trials[0][0]["completion_time"] == pytest.approx(
        0.5
    )
    assert not np.allclose(sim.target[0], tip)  # the next target was drawn


def test_choice_reaction_press_by_force():
    env = envs.make("choice_reaction")
    env.reset(seed=0)
    sim = env.sim
    s = np.zeros((1, sim.frame_skip, 4, 5))
    correct = sim.colour[0]
    wrong = (correct + 1) % 4
    s[0, :, wrong, 0] = 1
    s[0, :, wrong, 3] = 30.0  # a firm press on the wrong button
    out = sim.update(sim.ee_xpos.copy(), s.reshape(1, sim.frame_skip, -1))
    assert out.bonus[0] == 0.0 and sim.counts[0, 0] == 1
    s[:] = 0
    s[0, :, correct, 0] = 1
    s[0, :, correct, 3] = 10.0  # a touch without enough force
    assert sim.update(sim.ee_xpos.copy(), s.reshape(1, sim.frame_skip, -1)).bonus[0] == 0
    s[0, -1, correct, 3] = 30.0  # force inside the window
    assert sim.update(sim.ee_xpos.copy(), s.reshape(1, sim.frame_skip, -1)).bonus[0] == 1


def test_choice_reaction_contact_sensor_sees_a_real_press():
    """Put the fingertip against the correct button in the physics: the sensor reads force."""
    env = envs.make("choice_reaction")
    assert press_correct_button(env)


def press_correct_button(env) -> bool:
    """Put the fingertip just inside the displayed button's face (joint-grid search) and step:
    whether the task's contact sensor saw it."""
    env.reset(seed=0)
    sim = env.sim
    goal = sim.button_face[sim.colour[0]] + np.array([0.004, 0.0, 0.0])  # just inside the face
    best, best_q = np.inf, None
    for q in np.stack(np.meshgrid(*[np.linspace(-0.5, 2.5, 31)] * 3), -1).reshape(-1, 3):
        sim.qpos[0, sim.proprioception.arm.qpos] = q
        sim.batch.forward(stage=1)
        d = np.linalg.norm(sim.site_xpos[0, sim.proprioception.arm.end_effector] - goal)
        if d < best:
            best, best_q = d, q
    sim.qpos[0, sim.proprioception.arm.qpos] = best_q
    sim.qvel[0] = 0.0
    sim.batch.forward()
    env.step(np.zeros(env.action_space.shape))
    return bool(sim.tip_force[0].max() > 0.0 or sim.counts[0, 2] > 0)


@pytest.mark.parametrize("task", TASKS)
def test_every_task_runs_on_mobl26(task, mobl26_available):
    cfg = RewardConfig(effort_model="ejk", effort_weight=1.0)
    env = envs.make(task, model="mobl26", reward=cfg)
    assert env.action_space.shape == (26,)
    _, infos = rollout(env, 15)
    for reward, info in infos:
        assert reward == sum(info["reward_terms"].values())
    assert any(info["reward_raw"]["effort"] > 0 for _, info in infos)
    sim = env.sim
    assert np.all(sim.arm.workspace_low[0] > sim.arm.shoulder[0])  # targets in front


def test_pickle_roundtrip_gives_same_episode():
    env = envs.make("pointing", reward=RewardConfig(bonus_weight=3))
    clone = pickle.loads(pickle.dumps(env))
    a, _ = rollout(env, 20, seed=1)
    b, _ = rollout(clone, 20, seed=1)
    np.testing.assert_array_equal(a, b)
    assert clone.reward_config.bonus_weight == 3


def test_gymnasium_registration():
    import gymnasium as gym

    env = gym.make("hci/Pointing-v0", reward=RewardConfig(bonus_weight=2))
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape


def test_bad_task_and_model_names():
    with pytest.raises(EnvConfigError, match="did you mean 'pointing'"):
        envs.make("pointng")
    with pytest.raises(EnvConfigError, match="did you mean 'arm'"):
        envs.make("pointing", model="arms")


def test_user_model_errors(tmp_path):
    with pytest.raises(EnvConfigError, match="does not exist"):
        envs.make("pointing", model={"xml": str(tmp_path / "none.xml"), "end_effector": "tip"})
    xml = tmp_path / "m.xml"
    xml.write_text(
        "<mujoco><worldbody><body><joint type='hinge'/><geom size='0.1'/><site name='tip'/>"
        "</body></worldbody><actuator><motor joint='0' /></actuator></mujoco>".replace(
            "joint='0'", "joint='j'"
        ).replace("type='hinge'", "name='j' type='hinge'")
    )
    with pytest.raises(EnvConfigError, match="did you mean 'tip'"):
        envs.make("pointing", model={"xml": str(xml), "end_effector": "tipp"})
    with pytest.raises(EnvConfigError, match="no muscle actuators"):
        envs.make("pointing", model={"xml": str(xml), "end_effector": "tip"})


def test_user_model_with_unnamed_joints_runs(tmp_path):
    xml = tmp_path / "unnamed.xml"
    xml.write_text(
        "<mujoco><worldbody><site name='origin' pos='0.05 0 0.1'/><body>"
        "<joint type='hinge' axis='0 1 0'/>"
        "<geom type='capsule' fromto='0 0 0 0 0 -0.3' size='0.03'/>"
        "<site name='insertion' pos='0.05 0 -0.05'/><site name='tip' pos='0 0 -0.3'/>"
        "</body></worldbody><tendon><spatial name='flexor'><site site='origin'/>"
        "<site site='insertion'/></spatial></tendon>"
        "<actuator><muscle tendon='flexor' lengthrange='0.05 0.3'/></actuator></mujoco>"
    )
    env = envs.make("pointing", model={"xml": str(xml), "end_effector": "tip"})
    _, infos = rollout(env, 5)
    assert len(infos) == 5


def test_user_model_with_a_ball_joint_is_refused_clearly(tmp_path):
    # the observation reads the arm's joints as one block of qpos (an angle per joint)
    xml = tmp_path / "ball.xml"
    xml.write_text(
        "<mujoco><worldbody><body><joint name='shoulder' type='ball'/><geom size='0.05'/>"
        "<body pos='0 0 -0.3'><joint name='elbow' type='hinge'/><geom size='0.04'/>"
        "<site name='tip'/></body></body></worldbody>"
        "<actuator><muscle joint='elbow' lengthrange='-1 1'/></actuator></mujoco>"
    )
    with pytest.raises(
        EnvConfigError, match=r"angles \(qpos\) are not one contiguous block.*hinge or slide"
    ):
        envs.make("pointing", model={"xml": str(xml), "end_effector": "tip"})


def test_user_model_runs(tmp_path):
    from importlib.resources import files

    xml = files("envs") / "models" / "arm.xml"
    env = envs.make("tracking", model={"xml": str(xml), "end_effector": "fingertip"})
    _, infos = rollout(env, 10)
    assert len(infos) == 10


@pytest.mark.parametrize("speed", [2e3, 5e3])  # above our limit; so fast that MuJoCo resets
def test_a_diverging_simulation_ends_its_episode_with_a_physics_error(speed):
    env = envs.make("pointing")
    env.reset(seed=0)
    env.sim.qvel[0, 0] = speed
    _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert truncated and not terminated
    assert "physics diverged in pointing at step 1" in info["physics_error"]
    env.reset()
    _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert not (terminated or truncated) and "physics_error" not in info

    vec = BatchedVecEnv("pointing", 3, seed=0)
    vec.reset()
    vec.sim.qvel[1, 0] = speed
    _, _, dones, infos = vec.step(np.zeros((3, vec.action_space.shape[0])))
    assert dones.tolist() == [False, True, False]
    assert ["physics_error" in info for info in infos] == [False, True, False]
