"""The MuJoCo engines' options and their ranges, the one rule for the library and the tools
(the engine registry and the tools' arguments read them here; nothing here loads MuJoCo)."""
from __future__ import annotations

DEFAULT_TIMESTEP = 5e-4
CONTACT_TIMECONST = 2.0   # the contact's, the stop's and the latch's solref time constant, timesteps
# The timestep (s; above 2 ms a stance has fewer than 50 steps and the touchdown search loses
# its order, below 10 us a stride takes millions of steps) and the contact's solref time
# constant (timesteps; MuJoCo's contact is unstable below 2, and above 50 the foot sinks
# centimetres).
TIMESTEP_RANGE = (1e-5, 2e-3)
TIMECONST_RANGE = (2.0, 50.0)
# The foot's friction coefficient in the model where Params.mu is inf (the thesis's no-slip
# foot): MuJoCo's cone must be finite.  Measured on the full basin table of chapters 3-5 at
# 5 mm (1051 runs an engine): the rigid model's largest need in a run that survives is 2.71
# and the contact's largest use 2.60; 100 is about 37 times that.  The cone reaches 100
# only in the last strides of runs that fall, where the ground's normal force vanishes.
NO_SLIP_FRICTION = 100.0
