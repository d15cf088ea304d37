"""The Gymnasium environment is the closed loop's map: Gymnasium's own checker passes, an
LQR policy stepped through it visits exactly the states `closed_loop.run` visits, a fall
ends the episode with its reason, and bad arguments are one clear error."""
import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import slom_mj.envs  # noqa: F401  (registers slom_mj/Hopper-v0)
from slom_mj.closed_loop import run
from slom_mj.controllers import build
from slom_mj.envs import HopperEnv
from slom_mj.errors import InputError
from slom_mj.terrain import Terrain


@pytest.fixture(scope="module")
def env():
    return HopperEnv("reference")


def test_gymnasium_checker_passes(env):
    check_env(env, skip_render_check=True)
    made = gymnasium.make("slom_mj/Hopper-v0", engine="reference", inputs=("ds", "tau"))
    check_env(made.unwrapped, skip_render_check=True)
    assert made.observation_space.shape == (4,) and made.action_space.shape == (2,)


def test_an_lqr_policy_through_the_env_is_the_closed_loop(env):
    """The same map: bit for bit the states, inputs and hop count of `run` over a DAN step."""
    terrain = Terrain("DAN", -0.05)
    ref = run(env.rmap, build("lqr"), env.x_star, terrain, max_hops=40, until_converged=False)
    ctrl = build("lqr")
    obs, info = env.reset(options={"state": env.x_star, "terrain": terrain})
    ctrl.reset(obs)
    states, rewards = [], []
    for k in range(40):
        u = ctrl(obs, k)
        obs, reward, terminated, truncated, info = env.step(u)
        ctrl.applied(info["u"])
        ctrl.observe(obs)
        states.append(obs)
        rewards.append(reward)
        assert not terminated
    np.testing.assert_array_equal(np.array(states), np.array([h.x_next for h in ref.records]))
    # the reward is the regulation cost: it falls to 0 as the gait returns to its fixed point
    assert rewards[0] < -1.0 and -1e-8 < rewards[-1] <= 0.0


def test_a_fall_ends_the_episode_with_its_reason(env):
    obs, _ = env.reset(seed=1, options={"terrain": Terrain("UAN", 0.40)})   # above the foot's reach
    obs, reward, terminated, truncated, info = env.step(env.u_star)
    assert terminated and not truncated and info["status"] == "step_too_high"
    assert reward == pytest.approx(-env.fall_penalty) and "landing ground" in info["reason"]
    assert env.observation_space.contains(obs)
    with pytest.raises(InputError, match="step without a running episode"):
        env.step(env.u_star)


def test_seeded_resets_repeat_and_episodes_truncate():
    env = HopperEnv("reference", max_hops=3)
    a, _ = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    np.testing.assert_array_equal(a, b)
    flags = [env.step(env.u_star)[3] for _ in range(3)]
    assert flags == [False, False, True]
    with pytest.raises(InputError, match=r"call reset\(\) first"):    # a truncated episode has ended
        env.step(env.u_star)
    env.reset(seed=7)
    assert env.step(env.u_star)[3] is False


@pytest.mark.parametrize("kwargs, words", [
    (dict(max_hops=0), "max_hops=0: must be a whole number >= 1"),
    (dict(init_noise=(0.1, -1, 0)), "init_noise=(0.1, -1, 0): three standard deviations >= 0"),
    (dict(fall_penalty=math.nan), "fall_penalty=nan"),
    (dict(engine="nope"), "unknown engine 'nope'"),
    (dict(render_size="abc"), "render_size='abc': (width, height), whole numbers of pixels up to 1280 x 960"),
    (dict(render_size=(0, 10)), "render_size=(0, 10): (width, height)"),
])
def test_bad_arguments_are_named(kwargs, words):
    with pytest.raises(InputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        HopperEnv(**kwargs)


def test_bad_reset_options_are_named(env):
    with pytest.raises(InputError, match=r"options \['terain'\]"):
        env.reset(options={"terain": None})
    with pytest.raises(InputError, match=r"state of shape \(2,\)"):
        env.reset(options={"state": [1.0, 2.0]})


def test_bad_actions_terrains_and_options_are_named():
    env = HopperEnv("reference", inputs=("ds", "tau"))
    env.reset(seed=0)
    for action in ([0.05], [[0.05, 0.0]], None, "x"):
        with pytest.raises(InputError, match="HopperEnv.step action=.*: expected 2 numbers"):
            env.step(action)
    with pytest.raises(InputError, match="HopperEnv.reset terrain='UAN': must be a Terrain"):
        env.reset(options={"terrain": "UAN"})
    with pytest.raises(InputError, match="HopperEnv.reset options='state': a dict"):
        env.reset(options="state")
    with pytest.raises(InputError, match="HopperEnv terrain='UAN': must be a Terrain"):
        HopperEnv(terrain="UAN")
    with pytest.raises(InputError, match="fall_penalty='x'"):
        HopperEnv(fall_penalty="x")


def test_rgb_array_renders_the_end_of_each_stride():
    """render_mode="rgb_array": render() is the frame at the end of the last stride, drawn by
    slom_mj.render (None before the first step); the checker passes with it.  In a process of
    its own: MUJOCO_GL must be set before MuJoCo is first imported."""
    import json
    import os
    import subprocess
    import sys
    code = """
import json
import numpy as np
import gymnasium
import slom_mj.envs
from gymnasium.utils.env_checker import check_env
env = gymnasium.make("slom_mj/Hopper-v0", render_mode="rgb_array", render_size=(160, 120))
env.reset(seed=0)
before = env.render()
env.step(np.array([0.05]))
a = env.render()
env.step(np.array([0.05]))
b = env.render()
check_env(env.unwrapped)
print(json.dumps(dict(before=before is None, shape=list(a.shape), dtype=str(a.dtype),
                      moved=bool(np.any(a != b)))))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MUJOCO_GL="egl"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out == dict(before=True, shape=[120, 160, 3], dtype="uint8", moved=True)
    with pytest.raises(InputError, match="render_mode='human': None or 'rgb_array'"):
        HopperEnv(render_mode="human")
