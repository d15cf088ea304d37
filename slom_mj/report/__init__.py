"""python -m slom_mj.report: every table and figure of the thesis that this project
reproduces, regenerated on each engine, as one HTML page (and the same as Markdown).

    python -m slom_mj.report [--out report] [--engines reference,mujoco,mujoco-contact] [--resolution 0.001]
                             [--workers N] [--quick]

Each table shows the thesis's number, each engine's number, the difference, the tolerance
and PASS, KNOWN (a documented cause, linked to its section) or FAIL.  The tolerances and
the known reasons are `slom_mj.tolerances`, which the tests read too.  The basin tables
reuse the basin tool's resumable store (in the output folder), so a second run is
incremental and a killed run resumes.  With both MuJoCo engines, the section "rigid and
compliant" (`compliant.py`) sets every quantity of the two side by side and plots one
stride's error against the timestep for both.  --quick (1 cm basins, three controllers) is the
check CI runs.
"""
from .build import build_report, main, run

__all__ = ["build_report", "main", "run"]
