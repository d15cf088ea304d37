"""A Gymnasium environment of the hop-to-hop map: one step of the environment is one stride.

`HopperEnv` is the Poincare map of chapter 2 as a reinforcement-learning problem.  The
observation is the standard-position state x = (theta, ldot, thetadot), with the rotor's
speed w_r as a fourth entry where the torque is an input; the action is what a hop-to-hop
controller commands at flight phase 2: the spring retraction Delta s (m), and the rotor
torque tau (N m) with ``inputs=("ds", "tau")``.  The action is clipped to the actuators'
limits (and rounded to Params.ds_quantum, tau_quantum), exactly as the closed loop of
`slom_mj.closed_loop.run` applies it.  The reward regulates the gait to its fixed point
(x*, u*):

    r = -sum(((x_next - x*) / STATE_SCALE)^2) - sum(((u - u*) / INPUT_SCALE)^2)

with STATE_SCALE = (0.01 rad, 0.1 m/s, 0.1 rad/s, 1 rad/s) and INPUT_SCALE = (0.01 m,
0.1 N m), and -`fall_penalty` for a stride that fails (the hopper fell, its foot lifted, ...): that
step ends the episode (`terminated`), and `info` says why.  An episode is truncated after
`max_hops` strides.  The ground under landing k is `terrain.landing_height(k)`: a step
disturbance of section 3.1 (`slom_mj.terrain.Terrain`) or a random rough ground
(`RoughTerrain`); `reset(options={"terrain": ...})` changes it for one episode, and
``options={"state": x}`` starts from x instead of the fixed point plus `init_noise`.

    import gymnasium, slom_mj.envs
    env = gymnasium.make("slom_mj/Hopper-v0", engine="reference")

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
INPUT_SCALE = {"ds": 0.01, "tau": 0.1}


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
    fall_penalty : float
        Subtracted from the reward of the step that falls (default 100).
    render_mode : str, optional
        ``"rgb_array"``: ``render()`` draws the end of the last stride.
    render_size : (int, int)
        Its width and height in pixels.

    Notes
    -----
    The observation is the standard-position state; the reward is minus the regulation cost
    to the fixed point (states and inputs scaled by STATE_SCALE and INPUT_SCALE); a fall
    terminates the episode with its reason in ``info``.

    Examples
    --------
    >>> import gymnasium, slom_mj.envs
    >>> env = gymnasium.make("slom_mj/Hopper-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape
    (3,)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, engine: str = "reference", params: Params | None = None, inputs=("ds",),
                 terrain=FLAT, max_hops: int = 200, init_noise=(0.005, 0.05, 0.05),
                 fall_penalty: float = 100.0, render_mode: str | None = None, render_size=(320, 240)):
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
        noise = np.asarray(init_noise, dtype=float)
        if noise.shape != (3,) or not np.all(np.isfinite(noise) & (noise >= 0)):
            raise InputError(f"HopperEnv init_noise={init_noise!r}: three standard deviations >= 0")
        if not is_number(fall_penalty) or not np.isfinite(fall_penalty) or fall_penalty < 0:
            raise InputError(f"HopperEnv fall_penalty={fall_penalty!r}: must be a number >= 0")
        _check_terrain(terrain, "HopperEnv terrain")
        if not isinstance(inputs, (tuple, list)):     # a string would be read letter by letter
            raise InputError(f"HopperEnv inputs={inputs!r}: give a tuple of input names, ('ds',), ('tau',) "
                             "or ('ds', 'tau')")
        self.rmap, fp = nominal_fixed_point(engine, params, tuple(inputs))
        self.x_star, self.u_star = fp.x.copy(), fp.u.copy()
        self.terrain, self.max_hops, self.init_noise, self.fall_penalty = terrain, int(max_hops), noise, fall_penalty
        p = self.rmap.engine.params
        n = self.rmap.n
        bound = np.array([np.pi, SPEED_MAX, RATE_MAX, ROTOR_MAX])[:n]
        low = np.array([0.0, -SPEED_MAX, -RATE_MAX, -ROTOR_MAX])[:n]
        self.observation_space = spaces.Box(low, bound, dtype=np.float64)
        self.action_space = spaces.Box(np.array([0.0 if u == "ds" else -p.tau_max for u in self.rmap.inputs]),
                                       np.array([p.ds_max if u == "ds" else p.tau_max for u in self.rmap.inputs]),
                                       dtype=np.float64)
        self._u_scale = np.array([INPUT_SCALE[u] for u in self.rmap.inputs])
        self._state: State | None = None
        self._hop = 0
        self._episode_terrain = terrain
        self._last = None          # the last stride (with its trajectory when rendering)

    def __repr__(self) -> str:
        return (f"<HopperEnv {self.rmap.engine.name!r} inputs={self.rmap.inputs} "
                f"max_hops={self.max_hops}>")

    def reset(self, *, seed=None, options=None):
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
        return self.rmap.vector(self._state), self._info("ok", "")

    def step(self, action):
        if self._state is None:
            raise InputError("HopperEnv.step without a running episode: call reset() first (before the "
                             "first step, and after an episode ends)")
        try:
            a = np.asarray(action, dtype=float).reshape(-1) if action is not None else None
        except (TypeError, ValueError):
            a = None
        if a is None or np.ndim(action) > 1 or a.size != self.rmap.m:
            raise InputError(f"HopperEnv.step action={action!r}: expected {self.rmap.m} number"
                             f"{'s' if self.rmap.m > 1 else ''} ({', '.join(self.rmap.inputs)})")
        u, clipped = clip_inputs(self.rmap, a)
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
        if not ok:
            obs = self.rmap.vector(self._state)
            self._state = None
            return obs, -self.fall_penalty - cost_u, True, False, self._info(status, reason, u, clipped, H)
        self._state = res.state
        x = self.rmap.vector(res.state)
        cost_x = float(np.sum(((x - self.x_star) / STATE_SCALE[: x.size]) ** 2))
        truncated = self._hop >= self.max_hops
        if truncated:
            self._state = None      # the episode has ended: the next step needs reset(), as after a fall
        return x, -cost_x - cost_u, False, truncated, self._info(status, reason, u, clipped, H, res)

    def render(self):
        """With render_mode "rgb_array": the frame (height x width x 3, uint8) at the end of
        the last stride, drawn by `slom_mj.render.render` (the same scene as the tool's);
        None before the first step and without a render mode."""
        if self.render_mode is None or self._last is None or self._last.trajectory is None:
            return None
        import dataclasses
        from .render import render
        from .stride import Trajectory
        tr = self._last.trajectory
        last = [-1, -1]            # the stride's last sample, held for one frame at 20 fps: its end
        end = Trajectory(tr.t[last] + np.array([0.0, 0.05]), tr.q[last], tr.qd[last], tr.phase[last], tr.w_r[last])
        w, h = self.render_size
        return render([dataclasses.replace(self._last, trajectory=end)], w, h, fps=20.0,
                      params=self.rmap.engine.params, trace=False)[-1]

    def _info(self, status, reason, u=None, clipped=None, ground=None, res=None) -> dict:
        info = dict(status=status, reason=reason, hop=self._hop)
        if u is not None:
            info.update(u=u, clipped=clipped, ground=ground)
        if res is not None:
            info.update(x_foot=res.state.x_foot, friction_ratio=res.friction_ratio)
        return info


if "slom_mj/Hopper-v0" not in gymnasium.registry:
    gymnasium.register(id="slom_mj/Hopper-v0", entry_point="slom_mj.envs:HopperEnv")
