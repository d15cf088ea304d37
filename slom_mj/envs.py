"""A Gymnasium environment of the hop-to-hop map: one step of the environment is one stride.

`HopperEnv` is the Poincare map of chapter 2 as a reinforcement-learning problem.  The
observation is the standard-position state x = (theta, ldot, thetadot), with the rotor's
speed w_r as a fourth entry where the torque is an input; the action is what a hop-to-hop
controller commands at flight phase 2, normalised to [-1, 1] per input and mapped linearly
onto the actuator's range: the spring retraction Delta s in [0, Params.ds_max] m, and the
rotor torque tau in [-tau_max, tau_max] N m with ``inputs=("ds", "tau")`` (`inputs_of` and
`action_of` convert).  The input is then rounded to Params.ds_quantum, tau_quantum, exactly
as the closed loop of `slom_mj.closed_loop.run` applies it (``info["u"]``).

The reward (``reward="survival"``, the default; the convention of Gymnasium's own MuJoCo
tasks): for each hop the hopper lands and goes on,

    r = ALIVE_REWARD + TRACKING_REWARD * exp(-cost / 2),
    cost = sum(((x_next - x*) / STATE_SCALE)^2) + sum(((u - u*) / INPUT_SCALE)^2)

(ALIVE_REWARD = TRACKING_REWARD = 1, so 1 <= r <= 2), with STATE_SCALE = (0.01 rad,
0.1 m/s, 0.1 rad/s, 1 rad/s) and INPUT_SCALE = (0.01 m, 0.1 N m) about the gait's fixed
point (x*, u*); a stride that fails (the hopper fell, its foot lifted, ...) earns
-`fall_penalty` (default 0), ends the episode (`terminated`) and says why in `info`.  So a
fall is never better than staying up.  ``reward="quadratic"`` is the thesis's regulation
cost instead: r = -cost, and -`fall_penalty` (default 100) less the input's cost for a fall.
An episode is truncated after `max_hops` strides.  The ground under landing k is
`terrain.landing_height(k)`: a step disturbance of section 3.1 (`slom_mj.terrain.Terrain`)
or a random rough ground (`RoughTerrain`); `reset(options={"terrain": ...})` changes it
for one episode, and ``options={"state": x}`` starts from x instead of the fixed point plus
`init_noise` (default inside the thesis LQR's basin: it survives 19 of 20 seeded episodes
of 200 hops).  `HopperEnv.reference_policy()` is the thesis's LQR as a policy in the
environment's action units.

    import gymnasium, slom_mj
    env = gymnasium.make("slom_mj/Hopper-v0", engine="reference")

(the id is registered wherever gymnasium is loaded with slom_mj, before or after it).
Needs the optional extra ``slom_mj[gym]`` (gymnasium).
"""
from __future__ import annotations

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - the optional extra
    raise ImportError("the Gymnasium environment needs gymnasium: pip install 'slom_mj[gym]'") from exc

from .analysis import nominal_fixed_point
from .closed_loop import clip_inputs
from .errors import InputError, is_number
from .params import Params
from .stride import RATE_MAX, ROTOR_MAX, SPEED_MAX, SimulationError, State
from .scene import MAX_SIZE
from .terrain import FLAT

STATE_SCALE = np.array([0.01, 0.1, 0.1, 1.0])
INIT_NOISE_MAX = np.array([0.3, 3.0, 3.0])   # rad, m/s, rad/s: a start noise's largest standard deviations
INPUT_SCALE = {"ds": 0.01, "tau": 0.1}
ALIVE_REWARD = 1.0         # each hop the hopper lands and goes on
TRACKING_REWARD = 1.0      # at most, at the fixed point
REWARDS = ("survival", "quadratic")
REFERENCE_POLICIES = {("ds",): "lqr", ("tau",): "wheel-lqr", ("ds", "tau"): "dual-pole-thesis"}
# the start's offset from the fixed point (theta, ldot, thetadot): the thesis's LQR survives
# 19 of 20 seeded episodes of 200 hops from it (9 of 20 at five times as much)
INIT_NOISE = (0.001, 0.01, 0.01)


def _check_terrain(terrain, what: str):
    from .terrain import RoughTerrain, Terrain
    if not isinstance(terrain, (Terrain, RoughTerrain)):
        raise InputError(f"{what}={terrain!r}: must be a Terrain (e.g. Terrain('DAN', -0.05)) or a RoughTerrain")
    return terrain


class HopperEnv(gymnasium.Env):
    """The hop-to-hop map as a Gymnasium environment: one stride a step.

    Parameters
    ----------
    engine : str
        ``"reference"``, ``"reference-scipy"``, ``"mujoco"`` or ``"mujoco-contact"``.
    params : Params, optional
        The hopper (default ``Params()``).
    inputs : tuple of str
        ``("ds",)`` (the action is Delta s, m) or ``("ds", "tau")`` (and the torque, N m).
    terrain : Terrain or RoughTerrain
        The ground of every episode (default flat; ``reset(options={"terrain": ...})``
        changes it for one).
    max_hops : int
        Steps before an episode is truncated (default 200).
    init_noise : sequence of 3 floats
        Standard deviations of the start's offset from the fixed point (theta, ldot,
        thetadot), drawn from the environment's seeded generator.
    reward : str
        ``"survival"`` (default): a reward for each hop survived and a bounded tracking
        term; ``"quadratic"``: minus the thesis's regulation cost (see the module).
    fall_penalty : float, optional
        The reward of the step that falls is minus this (default 0 with "survival", 100
        with "quadratic").
    render_mode : str, optional
        ``"rgb_array"``: ``render()`` draws the end of the last stride.
    render_size : (int, int)
        Its width and height in pixels.

    Notes
    -----
    The observation is the standard-position state; the action is in [-1, 1] per input; the
    reward is one a hop survived plus up to one for tracking the fixed point; a fall
    terminates the episode with its reason in ``info``.

    Examples
    --------
    >>> import gymnasium, slom_mj
    >>> env = gymnasium.make("slom_mj/Hopper-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape
    (3,)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, engine: str = "reference", params: Params | None = None, inputs=("ds",),
                 terrain=FLAT, max_hops: int = 200, init_noise=INIT_NOISE, fall_penalty: float | None = None,
                 render_mode: str | None = None, render_size=(320, 240), reward: str = "survival"):
        if reward not in REWARDS:
            raise InputError(f"HopperEnv reward={reward!r}: choose {' or '.join(map(repr, REWARDS))}")
        if fall_penalty is None:
            fall_penalty = 0.0 if reward == "survival" else 100.0
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"HopperEnv render_mode={render_mode!r}: None or 'rgb_array' (frames by "
                             "slom_mj.render, offscreen: set MUJOCO_GL=egl or osmesa)")
        size_ok = isinstance(render_size, (tuple, list)) and len(render_size) == 2 and all(
            isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in render_size)
        if not size_ok or not (0 < render_size[0] <= MAX_SIZE[0] and 0 < render_size[1] <= MAX_SIZE[1]):
            raise InputError(f"HopperEnv render_size={render_size!r}: (width, height), whole numbers of pixels "
                             f"up to {MAX_SIZE[0]} x {MAX_SIZE[1]} (the model's offscreen framebuffer)")
        self.render_mode, self.render_size = render_mode, (int(render_size[0]), int(render_size[1]))
        if not isinstance(max_hops, (int, np.integer)) or isinstance(max_hops, bool) or max_hops < 1:
            raise InputError(f"HopperEnv max_hops={max_hops!r}: must be a whole number >= 1")
        try:
            noise = np.asarray(init_noise, dtype=float)
        except (TypeError, ValueError):
            noise = np.full(0, np.nan)
        if noise.shape != (3,) or not np.all(np.isfinite(noise) & (noise >= 0)):
            raise InputError(f"HopperEnv init_noise={init_noise!r}: three standard deviations >= 0")
        if np.any(noise > INIT_NOISE_MAX):
            raise InputError(f"HopperEnv init_noise={init_noise!r}: at most {list(INIT_NOISE_MAX)} (rad, m/s, rad/s): "
                             "a wider start noise draws states where the leg does not point up")
        if not is_number(fall_penalty) or not np.isfinite(fall_penalty) or fall_penalty < 0:
            raise InputError(f"HopperEnv fall_penalty={fall_penalty!r}: must be a finite number >= 0")
        _check_terrain(terrain, "HopperEnv terrain")
        if not isinstance(inputs, (tuple, list)) or not inputs:     # a string would be read letter by letter
            raise InputError(f"HopperEnv inputs={inputs!r}: give a tuple of one or two input names, ('ds',), "
                             "('tau',) or ('ds', 'tau')")
        self.rmap, fp = nominal_fixed_point(engine, params, tuple(inputs))
        self.x_star, self.u_star = fp.x.copy(), fp.u.copy()
        self.terrain, self.max_hops, self.init_noise, self.fall_penalty = terrain, int(max_hops), noise, fall_penalty
        p = self.rmap.engine.params
        n = self.rmap.n
        bound = np.array([np.pi, SPEED_MAX, RATE_MAX, ROTOR_MAX])[:n]
        low = np.array([0.0, -SPEED_MAX, -RATE_MAX, -ROTOR_MAX])[:n]
        self.observation_space = spaces.Box(low, bound, dtype=np.float64)
        self.reward_kind = reward
        # the actuators' ranges, onto which the normalised action [-1, 1] maps
        self.u_low = np.array([0.0 if u == "ds" else -p.tau_max for u in self.rmap.inputs])
        self.u_high = np.array([p.ds_max if u == "ds" else p.tau_max for u in self.rmap.inputs])
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.rmap.m,), dtype=np.float64)
        self._u_scale = np.array([INPUT_SCALE[u] for u in self.rmap.inputs])
        self._state: State | None = None
        self._hop = 0
        self._episode = 0          # episodes begun (a policy's reset hook reads it)
        self._applied = None       # the input the last step applied
        self._episode_terrain = terrain
        self._last = None          # the last stride (with its trajectory when rendering)

    def __repr__(self) -> str:
        return (f"<HopperEnv {self.rmap.engine.name!r} inputs={self.rmap.inputs} "
                f"max_hops={self.max_hops}>")

    def inputs_of(self, action) -> np.ndarray:
        """The actuators' inputs (m, N m) of a normalised action: [-1, 1] onto their range."""
        a = np.asarray(action, dtype=float)
        return self.u_low + 0.5 * (a + 1.0) * (self.u_high - self.u_low)

    def action_of(self, u) -> np.ndarray:
        """The normalised action of the actuators' inputs (the inverse of `inputs_of`)."""
        return 2.0 * (np.asarray(u, dtype=float) - self.u_low) / (self.u_high - self.u_low) - 1.0

    def reference_policy(self):
        """The thesis's controller for these inputs as a policy: ``policy(obs) -> action`` in
        this environment's action units, designed on this environment's engine (the LQR of
        (3.7) for Delta s, the wheel LQR of chapter 4 for the torque, chapter 5's pole
        placement for both).  It carries the controller's own state from call to call, and
        starts it again at each episode's first observation."""
        from .controllers import build
        name = REFERENCE_POLICIES[self.rmap.inputs]
        engine = self.rmap.engine.name
        ctrl = build(name, "reference" if engine.startswith("reference") else engine, self.rmap.engine.params)
        ctrl.at_setpoint(self.x_star, self.u_star)     # the plant's own gait (with a finite mu, a slipping one)
        env = self

        class Policy:
            def __init__(self):
                self.k, self.episode = 0, None

            def reset(self, obs) -> None:
                ctrl.reset(np.asarray(obs, dtype=float))
                self.k, self.episode = 0, env._episode

            def __call__(self, obs) -> np.ndarray:
                if self.episode != env._episode:
                    self.reset(obs)
                elif self.k:
                    ctrl.applied(env._applied)
                    ctrl.observe(np.asarray(obs, dtype=float))
                u = np.atleast_1d(ctrl(np.asarray(obs, dtype=float), self.k))
                self.k += 1
                return np.clip(env.action_of(u), -1.0, 1.0)

            def __repr__(self) -> str:
                return f"<the thesis's {name} as a policy of {env!r}>"
        return Policy()

    def reset(self, *, seed=None, options=None):
        if isinstance(seed, np.integer):      # numpy's integers are seeds too (Gymnasium takes int only)
            seed = int(seed)
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            raise InputError(f"HopperEnv.reset seed={seed!r}: a non-negative integer (or None)")
        super().reset(seed=seed)
        if options is not None and not isinstance(options, dict):
            raise InputError(f"HopperEnv.reset options={options!r}: a dict (keys 'state', 'terrain')")
        options = dict(options or {})
        unknown = set(options) - {"state", "terrain"}
        if unknown:
            raise InputError(f"HopperEnv.reset options {sorted(unknown)}: known are 'state' and 'terrain'")
        self._episode_terrain = _check_terrain(options.get("terrain", self.terrain), "HopperEnv.reset terrain")
        if "state" in options:
            try:
                x = np.asarray(options["state"], dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"HopperEnv.reset state={options['state']!r}: expected "
                                 f"{self.x_star.size} numbers") from None
            if x.shape != self.x_star.shape:
                raise InputError(f"HopperEnv.reset state of shape {x.shape}: expected {self.x_star.shape}")
            if not self.observation_space.contains(x):
                raise InputError(f"HopperEnv.reset state={x.tolist()}: outside the observation space "
                                 f"[{self.observation_space.low.tolist()}, {self.observation_space.high.tolist()}]")
        else:
            x = self.x_star.copy()
            x[:3] += self.init_noise * self.np_random.standard_normal(3)
        self._state = State.from_vector(x)
        self._hop = 0
        self._last = None
        self._episode += 1
        return self.rmap.vector(self._state), self._info("ok", "")

    def step(self, action):
        if self._state is None:
            raise InputError("HopperEnv.step without a running episode: call reset() first (before the "
                             "first step, and after an episode ends)")
        if np.ma.isMaskedArray(action):     # its mask would be dropped: a masked entry taken as a number
            shown = " ".join(repr(action).split())
            raise InputError(f"HopperEnv.step action={shown}: a masked array; give plain numbers")
        try:
            raw = np.asarray(action)
            # True and False are not amounts (True read as 1.0 was Delta s = ds_max)
            a = None if action is None or raw.dtype.kind not in "iuf" else raw.astype(float).reshape(-1)
            if isinstance(action, (list, tuple)) and any(isinstance(v, (bool, np.bool_)) for v in action):
                a = None
        except (TypeError, ValueError):
            a = None
        if a is None or np.ndim(action) > 1 or a.size != self.rmap.m:
            raise InputError(f"HopperEnv.step action={action!r}: expected {self.rmap.m} number"
                             f"{'s' if self.rmap.m > 1 else ''} ({', '.join(self.rmap.inputs)})")
        if not np.all(np.isfinite(a)):
            raise InputError(f"HopperEnv.step action={action!r}: must be finite numbers, in [-1, 1] "
                             "(beyond that they are clipped)")
        u, clipped = clip_inputs(self.rmap, self.inputs_of(np.clip(a, -1.0, 1.0)))
        clipped = clipped | (np.abs(a) > 1.0)
        self._applied = u
        H = self._episode_terrain.landing_height(self._hop)
        try:
            res = self.rmap.stride(self._state, u, landing_height=H, trajectory=self.render_mode is not None)
        except SimulationError as exc:
            status, reason, ok = "simulation_error", str(exc), False
        else:
            status, reason, ok = res.status, res.reason, res.ok
            self._last = res
        self._hop += 1
        cost_u = float(np.sum(((u - self.u_star) / self._u_scale) ** 2))
        survival = self.reward_kind == "survival"
        if not ok:
            obs = self.rmap.vector(self._state)
            self._state = None
            fell = -self.fall_penalty if survival else -self.fall_penalty - cost_u
            return obs, fell, True, False, self._info(status, reason, u, clipped, H)
        self._state = res.state
        x = self.rmap.vector(res.state)
        cost = float(np.sum(((x - self.x_star) / STATE_SCALE[: x.size]) ** 2)) + cost_u
        reward = ALIVE_REWARD + TRACKING_REWARD * float(np.exp(-0.5 * cost)) if survival else -cost
        truncated = self._hop >= self.max_hops
        if truncated:
            self._state = None      # the episode has ended: the next step needs reset(), as after a fall
        return x, reward, False, truncated, self._info(status, reason, u, clipped, H, res)

    def render(self):
        """With render_mode "rgb_array": the frame (height x width x 3, uint8) at the end of
        the last stride (after `reset`, the start), drawn by `slom_mj.render.render` (the
        same scene as the tool's), captioned with the hop; None without a render mode or an
        episode."""
        if self.render_mode is None:
            return None
        import dataclasses
        from .render import render
        from .stride import Trajectory
        w, h = self.render_size
        p = self.rmap.engine.params
        if self._last is None or self._last.trajectory is None:
            if self._state is None:
                return None
            from . import lagrangian as lg
            s = self._state        # the start: its standard position, held for one frame
            q, qd = lg.stance_q(p, s.x_foot, s.y_ground, p.L_to, s.theta, s.ldot, s.thetadot)
            start = Trajectory(np.array([0.0, 0.05]), np.array([q, q]), np.array([qd, qd]),
                               np.array(["stance", "stance"]), np.array([s.w_r, s.w_r]))
            return render(start, w, h, fps=20.0, params=p, trace=False, first_hop=0)[-1]
        tr = self._last.trajectory
        last = [-1, -1]            # the stride's last sample, held for one frame at 20 fps: its end
        end = Trajectory(tr.t[last] + np.array([0.0, 0.05]), tr.q[last], tr.qd[last], tr.phase[last], tr.w_r[last])
        return render([dataclasses.replace(self._last, trajectory=end)], w, h, fps=20.0, params=p,
                      trace=False, first_hop=self._hop)[-1]

    def _info(self, status, reason, u=None, clipped=None, ground=None, res=None) -> dict:
        info = dict(status=status, reason=reason, hop=self._hop)
        if u is not None:
            info.update(u=u, clipped=clipped, ground=ground)
        if res is not None:
            info.update(x_foot=res.state.x_foot, friction_ratio=res.friction_ratio)
        return info


from . import _register_env  # noqa: E402

_register_env(gymnasium)      # (slom_mj registers it too, wherever gymnasium is loaded)
