"""The book-keeping of one MuJoCo stride: its steps, its recorded trajectory, and the
figures its `StrideResult` carries."""
from __future__ import annotations

import mujoco
import numpy as np

from ..stride import OK, State, StrideResult, Trajectory, failure
from .devices import Devices


class StrideLog:
    """Steps the engine's data (counting them), records the trajectory when asked, and
    collects what the stride's result reports."""

    def __init__(self, dev: Devices, trajectory: bool):
        self.dev = dev
        self.times: dict = {}
        self.energies: dict = {}
        self.touchdown = (float("nan"), float("nan"))
        self.w_r_peak = 0.0
        self.friction_ratio = float("nan")
        self.foot_height_end_phase2 = float("nan")
        self.slip = 0.0
        self.penetration = 0.0
        self.impact_steps = 0
        self.constraint_rows: dict = {}
        self.recording = bool(trajectory)    # whether the samples are kept (self.rec)
        self.rec: list = []
        self.facts: dict = {}        # StrideResult fields found on the way (landing_state, touchdown_time, stance_end)
        dev.stepper.steps_taken = 0

    def step(self, label: str) -> None:
        mujoco.mj_step(self.dev.model, self.dev.data)
        self.dev.stepper.steps_taken += 1
        self.stepped(label)

    def stepped(self, label: str) -> None:
        """The book-keeping of a step just made (counted by whoever made it): the constraint
        rows seen, and the sample where a trajectory is recorded."""
        dev = self.dev
        d = dev.data
        if d.nefc > self.constraint_rows.get(label, 0):
            self.constraint_rows[label] = int(d.nefc)
        if self.recording:
            self.rec.append((d.time, d.qpos.copy(), d.qvel + 0.5 * dev.stepper.dt * d.qacc, label))

    def steps(self, n: int, label: str) -> None:
        dev = self.dev
        if n <= 0:
            return
        if not self.recording:
            mujoco.mj_step(dev.model, dev.data, nstep=n)
            dev.stepper.steps_taken += n
        else:
            for _ in range(n):
                self.step(label)

    def trim(self, n: int) -> None:
        """Forget the last n recorded samples (steps that are redone)."""
        if self.rec:
            del self.rec[-n:]

    def trajectory(self) -> Trajectory | None:
        if not self.rec:
            return None
        qs = [self.dev.coords.from_mujoco(qp, qv) for _, qp, qv, _ in self.rec]
        return Trajectory(np.array([r[0] for r in self.rec]), np.array([a for a, _, _ in qs]),
                          np.array([b for _, b, _ in qs]), np.array([r[3] for r in self.rec]),
                          np.array([c for _, _, c in qs]))

    def _common(self) -> dict:
        """What every result of the stride holds: its book-keeping, the trajectory and the
        facts found on the way (`facts`), so the result is built once."""
        return dict(phase_times=self.times, energies=self.energies, touchdown=self.touchdown,
                    w_r_peak=self.w_r_peak, friction_ratio=self.friction_ratio,
                    foot_height_end_phase2=self.foot_height_end_phase2, slip=self.slip,
                    penetration=self.penetration, impact_steps=self.impact_steps,
                    constraint_rows=dict(self.constraint_rows), trajectory=self.trajectory(), **self.facts)

    def fail(self, status: str, detail: str = "", t: float | None = None) -> StrideResult:
        """The failure `status` at t (the flight model's time if None)."""
        self.dev.stepper.check()
        return failure(status, self.dev.data.time if t is None else t, detail, **self._common())

    def done(self, state: State, t_end: float) -> StrideResult:
        self.dev.stepper.check()
        return StrideResult(status=OK, state=state, t_end=t_end, **self._common())
