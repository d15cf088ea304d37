"""The guards of the reference stride: the crossings that end a phase, each named once with
its direction and the status the stride ends with when it fires.  The scipy path makes its
solve_ivp events from them; the compiled path watches the same crossings in the same order
(its outcome codes hold every status here)."""
from __future__ import annotations

from dataclasses import dataclass

from ..stride import OK


@dataclass(frozen=True)
class Guard:
    """A zero crossing that ends a phase: `name`, the `direction` it is crossed in (-1: the
    watched value falls through zero, +1: it rises), and the `status` of a stride it ends
    ("ok": the phase's normal end, the stride goes on)."""

    name: str
    direction: int
    status: str

    def event(self, fun):
        """`fun(t, y)` as a terminal solve_ivp event of this guard."""
        fun.terminal = True
        fun.direction = self.direction
        return fun


# every flight phase: the body tipped through horizontal, back (theta = 0) or forward (pi)
TUMBLE = (Guard("tumbled back", -1, "fell"), Guard("tumbled forward", -1, "fell"))
# flight phases 1 and 2: the foot reaches the take-off ground before the leg is latched
FOOT_DOWN_EARLY = Guard("foot down early", -1, "foot_hit_ground")
# flight phase 3: the foot reaches the landing ground
TOUCHDOWN = Guard("touchdown", -1, OK)
# stance, in the order the events are watched: the leg at its stop (take-off), the ground's
# vertical force through zero (the foot lifts), the leg falling back or forward
STANCE = (Guard("stop", +1, OK), Guard("lift", -1, "foot_lifted"),
          Guard("fell back", -1, "fell"), Guard("fell forward", -1, "fell"))
# stance with a finite friction: the foot starts or stops sliding (the stance goes on)
SWITCH = Guard("stick-slip", -1, OK)
