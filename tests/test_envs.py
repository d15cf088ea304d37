"""The Gymnasium environment is the closed loop's map, and a task an agent can learn on:
Gymnasium's own checker passes, an LQR policy stepped through it visits the states
`closed_loop.run` visits, staying up earns more than falling, the thesis's LQR as a policy
survives, a numpy-only search learns a linear policy that beats random actions, a fall ends
the episode with its reason, and bad arguments are one clear error."""
import math
import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import slom_mj  # noqa: F401  (registers slom_mj/Hopper-v0)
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
    """The same map: the states, inputs and hop count of `run` over a DAN step (to the
    rounding of the action's normalisation, 1e-12), and the survival reward: one a hop and
    up to one more as the gait returns to its fixed point."""
    terrain = Terrain("DAN", -0.05)
    ref = run(env.rmap, build("lqr"), env.x_star, terrain, max_hops=40, until_converged=False)
    ctrl = build("lqr")
    obs, info = env.reset(options={"state": env.x_star, "terrain": terrain})
    ctrl.reset(obs)
    states, rewards = [], []
    for k in range(40):
        u = ctrl(obs, k)
        obs, reward, terminated, truncated, info = env.step(env.action_of(u))
        ctrl.applied(info["u"])
        ctrl.observe(obs)
        states.append(obs)
        rewards.append(reward)
        assert not terminated
    np.testing.assert_allclose(np.array(states), np.array([h.x_next for h in ref.records]), rtol=1e-12, atol=1e-12)
    assert all(1.0 <= r <= 2.0 for r in rewards) and rewards[0] < 1.5 and rewards[-1] > 2.0 - 1e-8


def test_staying_up_earns_more_than_falling():
    """The thesis's quadratic cost once made a fall (-100, and the episode over) the best
    strategy against hops that cost thousands: with the survival reward a hop survived earns
    at least 1 and a fall 0; the quadratic reward is an option."""
    env = HopperEnv("reference")
    env.reset(seed=0, options={"terrain": Terrain("UAN", 0.40)})    # above the foot's reach: a fall
    assert env.step(env.action_of(env.u_star))[1] == 0.0
    env.reset(seed=0)
    assert env.step(env.action_of([0.2]))[1] >= 1.0                 # a poor hop that lands
    q = HopperEnv("reference", reward="quadratic")
    q.reset(seed=0)
    assert q.step(q.action_of([0.2]))[1] < -100 and q.fall_penalty == 100.0


def test_the_reference_policy_survives_and_beats_random_actions():
    """The thesis's LQR as a policy (in the environment's action units) survives at least 18
    of 20 seeded episodes at the default start noise (measured: 19), with a mean return far
    above random actions' (measured: 379 against 2.2)."""
    env = HopperEnv("reference")
    policy = env.reference_policy()
    survived, returns = 0, []
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            obs, r, terminated, truncated, _ = env.step(policy(obs))
            total, done = total + r, terminated or truncated
        survived += not terminated
        returns.append(total)
    assert survived >= 18
    assert np.mean(returns) > 10 * _random_return(env, 20)


def test_the_reference_policy_regulates_about_the_plants_own_gait():
    """With mu = 0.3 the gait slides at every landing and its fixed point moves: the policy
    regulates about the environment's own fixed point (about the no-slip one it fell at hop
    6), and a NaN action is refused naming the action."""
    from slom_mj.params import Params
    env = HopperEnv("reference", params=Params(mu=0.3))
    policy = env.reference_policy()
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        while True:
            obs, _, terminated, truncated, _ = env.step(policy(obs))
            if terminated or truncated:
                break
        assert truncated and not terminated
    env.reset(seed=0)
    with pytest.raises(InputError, match=r"action=array\(\[nan\]\): must be finite numbers"):
        env.step(np.array([np.nan]))


def _random_return(env, episodes: int) -> float:
    rng = np.random.default_rng(0)
    out = []
    for seed in range(episodes):
        env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            _, r, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            total, done = total + r, terminated or truncated
        out.append(total)
    return float(np.mean(out))


def test_a_numpy_search_learns_a_linear_policy_that_beats_random_actions():
    """Learnable without a heavy dependency: the cross-entropy method over a linear policy
    a = b + W (x - x*) / STATE_SCALE (numpy only, seeded; 30 iterations of 30 policies, two
    episodes of at most 30 hops each: about 5 s) finds one that hops, over 20 new episodes,
    at least three times as long as random actions (measured: 10.3 hops against 1.2)."""
    from slom_mj.envs import STATE_SCALE
    env = HopperEnv("reference", max_hops=30)

    def episode(theta, seed):
        obs, _ = env.reset(seed=seed)
        hops, total = 0, 0.0
        while True:
            a = np.clip([theta[0] + theta[1:] @ ((obs - env.x_star) / STATE_SCALE[:3])], -1, 1)
            obs, r, terminated, truncated, _ = env.step(a)
            hops, total = hops + 1, total + r
            if terminated or truncated:
                return total, hops
    rng = np.random.default_rng(0)
    mean, std = np.zeros(4), np.array([0.5, 1.0, 1.0, 1.0])
    for it in range(30):
        pop = mean + std * rng.standard_normal((30, 4))
        scores = [np.mean([episode(th, 100 * it + s)[0] for s in (0, 1)]) for th in pop]
        elite = pop[np.argsort(scores)[-6:]]
        mean, std = 0.5 * mean + 0.5 * elite.mean(0), 0.5 * std + 0.5 * elite.std(0) + 0.02
    learned = np.mean([episode(mean, 10_000 + s)[1] for s in range(20)])
    rng = np.random.default_rng(1)
    random_hops = []
    for s in range(20):
        env.reset(seed=10_000 + s)
        hops = 0
        while True:
            *_, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 1))
            hops += 1
            if terminated or truncated:
                break
        random_hops.append(hops)
    assert learned >= 3 * np.mean(random_hops), (learned, np.mean(random_hops))


def test_importing_slom_mj_registers_the_id_before_or_after_gymnasium():
    """`gymnasium.make("slom_mj/Hopper-v0")` after `import slom_mj`, whichever is imported
    first; slom_mj alone does not import gymnasium (0.35 s)."""
    for code in ("import slom_mj, sys; assert 'gymnasium' not in sys.modules; import gymnasium",
                 "import gymnasium, slom_mj"):
        r = subprocess.run([sys.executable, "-c", code + "; gymnasium.make('slom_mj/Hopper-v0').reset(seed=0)"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr


def test_a_fall_ends_the_episode_with_its_reason(env):
    obs, _ = env.reset(seed=1, options={"terrain": Terrain("UAN", 0.40)})   # above the foot's reach
    obs, reward, terminated, truncated, info = env.step(env.action_of(env.u_star))
    assert terminated and not truncated and info["status"] == "step_too_high"
    assert reward == pytest.approx(-env.fall_penalty) and "landing ground" in info["reason"]
    assert env.observation_space.contains(obs)
    with pytest.raises(InputError, match="step without a running episode"):
        env.step(env.action_of(env.u_star))


def test_seeded_resets_repeat_and_episodes_truncate():
    env = HopperEnv("reference", max_hops=3)
    a, _ = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    np.testing.assert_array_equal(a, b)
    a0 = env.action_of(env.u_star)
    flags = [env.step(a0)[3] for _ in range(3)]
    assert flags == [False, False, True]
    with pytest.raises(InputError, match=r"call reset\(\) first"):    # a truncated episode has ended
        env.step(a0)
    env.reset(seed=7)
    assert env.step(a0)[3] is False


@pytest.mark.parametrize("kwargs, words", [
    (dict(max_hops=0), "max_hops=0: must be a whole number >= 1"),
    (dict(init_noise=(0.1, -1, 0)), "init_noise=(0.1, -1, 0): three standard deviations >= 0"),
    (dict(fall_penalty=math.nan), "fall_penalty=nan"),
    (dict(engine="nope"), "unknown engine 'nope'"),
    (dict(render_size="abc"), "render_size='abc': (width, height), whole numbers of pixels up to 1280 x 960"),
    (dict(render_size=(0, 10)), "render_size=(0, 10): (width, height)"),
    (dict(reward="cost"), "reward='cost': choose 'survival' or 'quadratic'"),
    (dict(fall_penalty=math.inf), "fall_penalty=inf: must be a finite number >= 0"),
    (dict(init_noise="abc"), "init_noise='abc': three standard deviations >= 0"),
    (dict(inputs=()), "inputs=(): give a tuple of one or two input names"),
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
    slom_mj.render, and after reset() the start; the checker passes with it and warns of
    nothing.  In a process of its own: MUJOCO_GL must be set before MuJoCo is first imported."""
    import json
    import os
    code = """
import json, warnings
import numpy as np
import gymnasium
import slom_mj
from gymnasium.utils.env_checker import check_env
env = gymnasium.make("slom_mj/Hopper-v0", render_mode="rgb_array", render_size=(160, 120))
env.reset(seed=0)
before = env.render()
a0 = env.unwrapped.action_of([0.05])
env.step(a0)
a = env.render()
env.step(a0)
b = env.render()
with warnings.catch_warnings():
    warnings.simplefilter("error")
    check_env(env.unwrapped)
print(json.dumps(dict(before=list(before.shape), shape=list(a.shape), dtype=str(a.dtype),
                      moved=bool(np.any(a != b)))))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MUJOCO_GL="egl"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out == dict(before=[120, 160, 3], shape=[120, 160, 3], dtype="uint8", moved=True)
    with pytest.raises(InputError, match="render_mode='human': None or 'rgb_array'"):
        HopperEnv(render_mode="human")
