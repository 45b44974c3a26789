"""Keyboard typing: real key presses, the phrase set, CER, and the mirrored second hand."""

import mujoco
import numpy as np
import pytest

import envs
from envs.errors import EnvConfigError
from envs.phrases import EVAL_PHRASES, PHRASES, cer, levenshtein
from envs.rewards import RewardConfig
from envs.tasks.keyboard import KEYBOARD_HALF_DEPTH
from envs.tasks.typing import KEYS, OFFSET_SCALE


def push(env, key, force, steps=10):
    """Push one key cap down with a force (N) while the arm hangs relaxed."""
    sim = env.sim
    xfrc = sim.batch.bind("xfrc_applied")
    body = sim.model.body("key_space" if key == " " else f"key_{key}").id
    xfrc[:] = 0.0
    xfrc[0, body, 2] = -force
    infos = []
    for _ in range(steps):
        infos.append(env.step(np.zeros(env.action_space.shape)))
        if infos[-1][2] or infos[-1][3]:
            break
    xfrc[:] = 0.0
    return infos


def test_a_key_registers_only_past_its_activation_depth():
    env = envs.make("typing")
    env.reset(seed=0)
    push(env, "u", 1.5)  # 1.5 N: about 2.5 of 8 mm, short of the 6 mm activation depth
    assert env.sim.typed[0] == []
    push(env, "u", 6.0)
    assert env.sim.typed[0] == ["u"]


def test_a_press_registers_only_on_the_key_touched():
    env = envs.make("typing")
    env.reset(seed=0)
    sim = env.sim
    push(env, "h", 6.0)
    depth = -sim.qpos[0, sim.key_qpos] / sim.travel
    assert sim.typed[0] == ["h"]
    pressed = {KEYS[k] for k in np.flatnonzero(depth > 0.5)}
    assert pressed == {"h"}  # its neighbours g, j, y, u, b, n did not move


def test_pressing_the_target_gives_the_bonus_and_ends_the_episode():
    env = envs.make("typing", reward=RewardConfig(bonus_weight=30.0))
    env.reset(seed=0)
    target = KEYS[env.sim.target[0]]
    *_, (_, reward, terminated, truncated, info) = push(env, target, 6.0)
    assert terminated and not truncated
    assert info["reward_terms"]["bonus"] == 30.0
    assert info["episode_metrics"]["success_rate"] == 1.0
    assert info["episode_metrics"]["cer"] == 0.0


def test_a_wrong_key_ends_the_episode_as_a_typing_error():
    env = envs.make("typing")
    env.reset(seed=0)
    target = KEYS[env.sim.target[0]]
    wrong = next(KEYS[k] for k in env.sim.own_keys if KEYS[k] != target)
    *_, (_, reward, terminated, truncated, info) = push(env, wrong, 6.0)
    assert terminated or truncated
    assert info["episode_metrics"]["success_rate"] == 0.0
    assert info["episode_diagnostics"]["typed"] == wrong
    assert info["episode_diagnostics"]["wrong_presses"] == 1.0


def test_cer_counts_insertions_deletions_and_substitutions():
    assert cer("hello", "hello") == 0.0
    assert cer("helo", "hello") == pytest.approx(1 / 5)  # a deletion
    assert cer("helllo", "hello") == pytest.approx(1 / 5)  # an insertion
    assert cer("jello", "hello") == pytest.approx(1 / 5)  # a substitution
    assert cer("", "abc") == 1.0 and cer("abcabc", "abc") == 1.0
    assert levenshtein("kitten", "sitting") == 3
    with pytest.raises(ValueError):
        cer("a", "")


def test_phrase_set_is_large_short_typeable_and_fixed():
    assert len(PHRASES) >= 500 and len(set(PHRASES)) == len(PHRASES)
    assert all(0 < len(p) < 40 and set(p) <= set(KEYS) for p in PHRASES)
    assert len(EVAL_PHRASES) == 50 and EVAL_PHRASES == PHRASES[:50]
    from envs.phrases import make_phrases

    assert make_phrases() == PHRASES  # the same set on every machine


@pytest.mark.parametrize("model", ["arm", "mobl26"])
def test_the_mirrored_hand_moves_as_the_mirror_image_of_the_right_hand(model, request):
    if model == "mobl26":  # a rotated trunk, muscles anchored on it, coupled shoulder girdle
        request.getfixturevalue("mobl26_available")
    one = envs.make("typing", model=model, phrase=True)
    two = envs.make("typing", model=model, hands=2, phrase=True)
    left = {KEYS[k] for k in np.flatnonzero(two.sim.key_hand == 1)}
    assert 0 < len(left) < len(KEYS) and "q" in left and "p" not in left
    one.sim.next_phrase = "p"  # the right hand
    two.sim.next_phrase = "q"  # the left hand
    one.reset(seed=0)
    two.reset(seed=0)
    assert two.sim.active[0] == 1
    assert two.action_space.shape == one.action_space.shape  # one hand's muscles
    u = np.random.default_rng(0).uniform(0, 0.6, (30, one.action_space.shape[0]))
    for a in u:
        obs_one = one.step(a)[0]
        obs_two = two.step(a)[0]
    mid = one.sim.arm.midline_y
    tip_right = one.sim.ee_xpos[0]
    left_tip = two.sim.model.site("left_" + one.sim.arm.end_effector).id
    tip_left = two.sim.site_xpos[0, left_tip]
    np.testing.assert_allclose(tip_left, tip_right * [1, -1, 1] + [0, 2 * mid, 0], atol=1e-5)
    # proprioception is the same in both; only the task part (target) differs
    np.testing.assert_allclose(obs_two[:-6], obs_one[:-6], atol=1e-4)
    # the muscles pull along mirrored paths: every left tendon as long as its right original
    m_one, m_two = one.sim.model, two.sim.model
    right, left = one.sim.batch.bind("ten_length")[0], two.sim.batch.bind("ten_length")[0]
    for i in range(m_one.ntendon):
        name = m_one.tendon(i).name
        assert abs(right[i] - left[m_two.tendon("left_" + name).id]) < 1e-5, name


def test_two_hands_type_a_phrase_key_by_key():
    env = envs.make("typing", hands=2, phrase=True)
    env.sim.next_phrase = "qp"
    obs, _ = env.reset(seed=0)
    assert env.sim.active[0] == 1  # q: the left hand
    assert obs.shape == env.observation_space.shape
    obs = push(env, "q", 6.0, steps=3)[-1][0]
    assert env.sim.active[0] == 0  # p: the right hand
    assert obs.shape == env.observation_space.shape
    push(env, "x", 6.0, steps=3)  # under the resting left hand: not typed
    push(env, "m", 6.0, steps=3)  # near the right hand: a typing error
    *_, (_, _, terminated, truncated, info) = push(env, "p", 6.0, steps=3)
    assert terminated or truncated
    assert info["episode_diagnostics"]["typed"] == "qmp"
    assert info["episode_metrics"]["cer"] == pytest.approx(1 / 2)


def test_bad_typing_configs_fail_clearly():
    with pytest.raises(EnvConfigError, match="hands"):
        envs.make("typing", hands=3)
    with pytest.raises(EnvConfigError, match="activation_depth"):
        envs.make("typing", activation_depth=0.02)
    env = envs.make("typing", phrase=True)
    env.sim.next_phrase = "hello!"
    with pytest.raises(EnvConfigError, match="not on the keyboard"):
        env.reset(seed=0)


def test_chained_practice_moves_on_after_a_press_and_stops_at_a_mistake():
    env = envs.make("typing", keys_per_episode=3)
    env.reset(seed=0)
    sim = env.sim
    first = KEYS[sim.target[0]]
    *_, (_, _, terminated, truncated, _) = push(env, first, 6.0)
    assert not (terminated or truncated) and sim.trial_index[0] == 1  # the next key, no reset
    target = KEYS[sim.target[0]]
    wrong = next(KEYS[k] for k in sim.own_keys if KEYS[k] not in (target, first))
    *_, (_, _, terminated, truncated, info) = push(env, wrong, 6.0)
    assert terminated
    m = info["episode_metrics"]
    assert m["success_rate"] == pytest.approx(1 / 3)
    assert m["cer"] == pytest.approx(2 / 3)  # one substitution, one key never asked for


def test_chained_practice_can_go_on_after_a_mistake_as_phrase_typing_does():
    env = envs.make("typing", keys_per_episode=3, stop_at_mistake=False)
    env.reset(seed=0)
    sim = env.sim
    target = KEYS[sim.target[0]]
    wrong = next(KEYS[k] for k in sim.own_keys if KEYS[k] != target)
    steps = push(env, wrong, 6.0)
    assert not any(term or trunc for _, _, term, trunc, _ in steps)
    assert sim.trial_index[0] == 1  # on to the next key
    assert all(info["reward_terms"]["bonus"] == 0.0 for *_, info in steps)
    steps = push(env, KEYS[sim.target[0]], 6.0)
    assert not any(term or trunc for _, _, term, trunc, _ in steps)
    assert sim.trial_index[0] == 2
    bonus = [info["reward_terms"]["bonus"] for *_, info in steps]
    assert bonus.count(sim.reward_config.bonus_weight) == 1  # the correct press, once
    # the last press ends the practice as a truncation: typing would go on, so ending it
    # (with wrong presses) must not look like a way out of the distance cost
    wrong = next(KEYS[k] for k in sim.own_keys if k != sim.target[0])
    *_, (_, _, terminated, truncated, info) = push(env, wrong, 6.0)
    assert truncated and not terminated and "episode_metrics" in info


def test_practice_can_leave_a_trial_on_after_a_wrong_press_as_the_paper_does():
    env = envs.make("typing", retry_after_mistake=True)  # one key, a mistake would end it
    env.reset(seed=0)
    sim = env.sim
    target = sim.target[0]
    wrong = next(KEYS[k] for k in sim.own_keys if k != target)
    steps = push(env, wrong, 6.0)
    assert not any(term or trunc for _, _, term, trunc, _ in steps)
    assert sim.trial_index[0] == 0 and sim.target[0] == target  # the same key, still on
    *_, (_, _, terminated, _, info) = push(env, KEYS[target], 6.0)
    assert terminated and info["episode_metrics"]["success_rate"] == 1.0
    diagnostics = info["episode_diagnostics"]
    assert diagnostics["typed"] == wrong + KEYS[target] and diagnostics["wrong_presses"] == 1.0
    phrase = envs.make("typing", phrase=True, retry_after_mistake=True)
    assert not phrase.sim.retry  # phrases move on after a wrong key, as typists do


def test_a_wrong_press_can_use_up_some_of_the_key_s_time_as_correcting_it_would():
    env = envs.make("typing", retry_after_mistake=True, mistake_seconds=1.0)
    env.reset(seed=0)
    sim = env.sim
    target = sim.target[0]
    wrong = next(KEYS[k] for k in sim.own_keys if k != target)
    lived = len(push(env, wrong, 6.0, steps=3))
    assert sim.target[0] == target and sim.trial_t[0] == lived + 1.0 / sim.dt
    for _ in range(2):  # two more wrong presses use up the rest of the key's 3 s
        lived += len(push(env, wrong, 0.0, steps=3))  # the key springs back
        steps = push(env, wrong, 6.0, steps=3)
        lived += len(steps)
    *_, (_, _, terminated, truncated, info) = steps
    assert lived < sim.trial_steps_max / 2  # timed out after 0.9 s of 3
    assert truncated and not terminated and info["episode_metrics"]["success_rate"] == 0.0
    with pytest.raises(EnvConfigError, match="needs retry_after_mistake"):
        envs.make("typing", mistake_seconds=1.0)
    with pytest.raises(EnvConfigError, match="mistake_seconds"):
        envs.make("typing", retry_after_mistake=True, mistake_seconds=-1.0)


def test_practice_can_draw_keys_as_often_as_two_hands_type_them_in_phrases():
    uniform = envs.make("typing").sim
    frequent = envs.make("typing", keys_by_frequency=True).sim
    space = KEYS.index(" ")

    def share_of_space(sim) -> float:
        drawn = []
        for _ in range(2000):
            sim.new_trial(0)
            drawn.append(sim.target[0])
        assert set(drawn) == set(sim.own_keys.tolist())  # every one of the hand's keys
        return drawn.count(space) / len(drawn)

    assert abs(share_of_space(uniform) - 1 / len(uniform.own_keys)) < 0.03
    assert 0.15 < share_of_space(frequent) < 0.21  # a sixth of two hands' typing


def test_practice_can_rest_the_arm_between_keys_as_the_idle_hand_does():
    env = envs.make("typing", keys_per_episode=3, rest_between_keys=1.0)
    env.reset(seed=0)
    sim = env.sim
    clock = sim.batch.bind("time")
    rests = []
    for _ in range(2):
        push(env, KEYS[sim.target[0]], 6.0)
        rests.append(clock[0] - sim.t[0] * sim.dt)  # simulated time beyond the env's steps
    assert sim.trial_index[0] == 2 and not sim.finished[0]
    assert 0 < rests[0] < rests[1] <= 2.0 + 1e-9  # two rests of up to 1 s each
    assert np.allclose(np.array(rests) / sim.dt, np.round(np.array(rests) / sim.dt))
    with pytest.raises(EnvConfigError, match="rest_between_keys"):
        envs.make("typing", rest_between_keys=-1.0)


def test_the_active_hand_does_not_observe_the_key_the_idle_hand_rests_on():
    env = envs.make("typing", hands=2, phrase=True)
    env.sim.next_phrase = "qp"
    env.reset(seed=0)
    push(env, "q", 6.0, steps=3)  # the left hand's key; the right hand types p next
    xfrc = env.sim.batch.bind("xfrc_applied")
    xfrc[0, env.sim.model.body("key_q").id, 2] = -6.0  # the resting left hand holds q down
    obs = env.step(np.zeros(env.action_space.shape))[0]
    assert env.sim.active[0] == 0 and env.sim._depths()[0, KEYS.index("q")] > 0.75
    assert obs[-2] < 0.05  # deepest other key: at rest (4% under gravity); q is the idle hand's
    push(env, "m", 3.0, steps=3)  # near the right hand: observed (pressed short of typing)
    assert env.sim.typed[0] == ["q"]
    assert env.sim.observation()[0, -2] > 0.3


def test_practice_can_shift_the_keyboard_and_observes_where_the_keys_are():
    env = envs.make("typing", keyboard_jitter=0.03)
    sim = env.sim
    tops = []
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        top = sim.site_xpos[0, sim.key_top[sim.target[0]]]
        tip = sim.ee_xpos[0]
        np.testing.assert_allclose(obs[-6:-3], (top - tip) * OFFSET_SCALE, rtol=1e-5, atol=1e-5)
        tops.append(sim.site_xpos[0, sim.key_top].copy())
    shift = tops[1] - tops[0]
    assert 0 < np.abs(shift[0, :2]).max() <= 0.06 and np.allclose(shift, shift[0])  # rigidly
    assert np.allclose(shift[:, 2], 0.0)


def _reach_error(model, data, qpos_adr, dof_adr, limits, site, goal):
    """Closest the site gets to `goal` (m) by damped least squares within the joint limits."""
    best = np.inf
    for start in (0.5, 0.2, 0.8):  # a few starting postures across the joint ranges
        data.qpos[qpos_adr] = limits[:, 0] + start * (limits[:, 1] - limits[:, 0])
        jac = np.zeros((3, model.nv))
        for _ in range(200):
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            error = goal - data.site_xpos[site]
            mujoco.mj_jacSite(model, data, jac, None, site)
            j = jac[:, dof_adr]
            step = j.T @ np.linalg.solve(j @ j.T + 1e-4 * np.eye(3), error)
            data.qpos[qpos_adr] = np.clip(data.qpos[qpos_adr] + step, limits[:, 0], limits[:, 1])
        best = min(best, float(np.linalg.norm(error)))
    return best


def _worst_reach(**kwargs):
    """Per key, how far the hand that types it stays from pressing it (m), at best."""
    env = envs.make("typing", hands=2, phrase=True, **kwargs)
    sim, m = env.sim, env.sim.model
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    radius = m.geom("ee_contact").size[0]
    pressed = np.array([0.0, 0.0, radius - sim.activation])  # fingertip sphere centre, pressed
    worst = {}
    for k, key in enumerate(KEYS):
        hand = sim.hand_list[sim.key_hand[k]].proprioception.arm
        qpos_adr, dof_adr = np.arange(m.nq)[hand.qpos], np.arange(m.nv)[hand.dofs]
        joints = [j for j in range(m.njnt) if m.jnt_qposadr[j] in qpos_adr]
        top = sim.space_sites[sim.key_hand[k]] if key == " " else sim.key_top[k]
        goal = data.site_xpos[top] + pressed
        limits = m.jnt_range[joints]
        worst[key] = _reach_error(m, data, qpos_adr, dof_adr, limits, hand.end_effector, goal)
    return worst


def test_the_keyboard_can_be_placed_where_each_hand_reaches_every_key_it_types():
    placed = _worst_reach(keyboard_offset=(0.45, -0.36))
    assert max(placed.values()) < 0.003, sorted(placed.items(), key=lambda kv: -kv[1])[:4]
    # at the default placement only b, nearest the body at the midline, is (just) out of reach
    default = _worst_reach()
    assert 0.003 < default["b"] < 0.01
    assert max(v for k, v in default.items() if k != "b") < 0.005
    closer = _worst_reach(keyboard_offset=(0.40, -0.32))
    assert closer["b"] > 0.03 and closer["v"] > 0.02
    with pytest.raises(EnvConfigError, match="keyboard_offset"):
        envs.make("typing", keyboard_offset=(-0.1, 0.0))


@pytest.mark.parametrize(
    "model, start",
    [
        ("arm", "start_over_home_row"),
        ("mobl26", "start_over_home_row"),
        ("mobl26", "start_at_near_edge"),
    ],
)
def test_typing_can_start_with_the_fingertip_near_the_keys(model, start, request):
    if model == "mobl26":  # its shoulder girdle follows the humerus (joint equalities)
        request.getfixturevalue("mobl26_available")
    env = envs.make("typing", model=model, hands=2, phrase=True, **{start: True})
    env.sim.next_phrase = "j"
    env.reset(seed=0)
    sim, m = env.sim, env.sim.model
    j_top = sim.site_xpos[0, m.site("key_j_top").id]
    point = j_top + [0, 0, 0.02]
    if start == "start_at_near_edge":  # over the near edge, in j's line
        point[0] = sim.keyboard_pos[0] - 2.3 * sim.pitch
    np.testing.assert_allclose(sim.ee_xpos[0], point, atol=1e-3)
    left_tip = sim.site_xpos[0, m.site("left_" + sim.arm.end_effector).id]
    mid = sim.arm.midline_y
    np.testing.assert_allclose(left_tip, sim.ee_xpos[0] * [1, -1, 1] + [0, 2 * mid, 0], atol=1e-5)
    data = mujoco.MjData(m)  # a posture the model's constraints hold: no equality violated
    data.qpos[:] = sim.qpos[0]
    mujoco.mj_forward(m, data)
    equality = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert np.all(np.abs(data.efc_pos[equality]) < 1e-6)
    first = sim.ee_xpos[0].copy()
    for _ in range(2):  # relaxed, the arm sinks (onto the keys); it is not flung away
        env.step(np.zeros(env.action_space.shape))
    assert np.linalg.norm(sim.ee_xpos[0] - first) < 0.04
    default = envs.make("typing", model=model)
    default.reset(seed=0)
    assert default.sim.ee_xpos[0][2] < j_top[2] - 0.2  # by default: the hanging start pose


def test_typing_takes_one_start_posture_that_the_arm_reaches():
    with pytest.raises(EnvConfigError, match="set one of them"):
        envs.make("typing", start_over_home_row=True, start_at_near_edge=True)
    # arm's shoulder has no rotation: its fingertip does not come that near the body in j's line
    with pytest.raises(EnvConfigError, match="start_at_near_edge on model 'arm': no posture"):
        envs.make("typing", model="arm", start_at_near_edge=True)


@pytest.mark.parametrize("desk", [False, True])
def test_the_relaxed_mobl26_hand_swings_under_the_keyboard_unless_a_desk_is_there(
    desk, mobl26_available
):
    env = envs.make("typing", model="mobl26", desk=desk)
    env.reset(seed=0)
    sim = env.sim
    near_edge = sim.keyboard_pos[0] - KEYBOARD_HALF_DEPTH * sim.pitch
    for _ in range(150):  # 1.5 s without excitation
        env.step(np.zeros(env.action_space.shape))
    x, _, z = sim.ee_xpos[0]
    assert z < sim.keyboard_pos[2] - 0.1  # below the keyboard either way
    if desk:  # held at the desk's near face
        assert near_edge - 0.02 < x < near_edge
    else:  # under the keyboard's footprint
        assert x > near_edge + 0.05
