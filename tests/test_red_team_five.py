"""What the fourth red-team pass's re-check still found unclear: a hand-made Linearization
whose shapes or names do not fit, or that is changed after it was built; the thesis's
printed design asked for another hopper; a benchmark's standard output closed or full; a
tool's child process started with standard error closed."""
import dataclasses
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from slom_mj import Params, ThesisDesignWarning, build_controller
from slom_mj.errors import InputError
from slom_mj.linearization import Linearization

ROOT = Path(__file__).resolve().parent.parent


def _lin(n=3, m=1, **changes):
    fields = dict(A=np.eye(n), B=np.ones((n, m)), x=np.zeros(n), u=np.zeros(m), dx=np.ones(n), du=np.ones(m))
    fields.update(changes)
    return Linearization(**fields)


@pytest.mark.parametrize("make, words", [
    (lambda: _lin(5), "5 states and 1 inputs; the return map has 1 to 4 states"),
    (lambda: _lin(3, 3), "3 states and 3 inputs; the return map has 1 to 4 states (theta, ldot, thetadot, "
                         "w_r) and 1 or 2 inputs (ds, tau)"),
    (lambda: _lin(3, 2, inputs=("ds",)), "inputs=('ds',) for 2 inputs: name each of them once"),
    (lambda: _lin(3, 1, states=("theta", "theta", "ldot")), "states=('theta', 'theta', 'ldot') for 3 states"),
    (lambda: _lin(3, 1, states=("theta", "ldot")), "states=('theta', 'ldot') for 3 states"),
    (lambda: _lin(3, 1, inputs=("theta",)), "unknown name 'theta' among the inputs; inputs are ds, tau"),
    (lambda: _lin(3, 1, states="theta"), "states='theta': give a tuple of names"),
    (lambda: _lin(3, 1, dx=np.ones(2)), "dx (2,)"),
    (lambda: _lin(3, 1, du=[np.nan]), "must be finite numbers"),
])
def test_a_hand_made_linearization_that_does_not_fit_is_named(make, words):
    with pytest.raises(InputError) as exc:
        make()
    assert words in str(exc.value), str(exc.value)


def test_a_linearization_cannot_be_changed_after_it_is_built():
    """Its eigenvalues are A's: A (or any field) assigned or edited in place would leave
    them, and to_statespace's labels, describing another model."""
    lin = _lin(3, 1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        lin.A = np.zeros((3, 3))
    for name in ("A", "B", "x", "u", "dx", "du", "eigenvalues"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(lin, name)[0] = 7.0
    assert lin.states == ("theta", "ldot", "thetadot") and lin.inputs == ("ds",)
    assert lin.to_statespace().nstates == 3


def test_the_thesis_design_for_another_hopper_says_so():
    """build_controller(source="thesis") gives the printed gains and setpoint whatever the
    hopper: for another hopper (mu aside) a ThesisDesignWarning says so, naming it."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", ThesisDesignWarning)
        build_controller("lqr", "thesis")
        build_controller("lqr", "thesis", Params(mu=0.5))
    with pytest.warns(ThesisDesignWarning, match=r"not this one's \(m_b = 3.3\)") as record:
        K = build_controller("lqr", "thesis", Params(m_b=3.3)).K
    assert record[0].filename == __file__            # it points at the caller
    np.testing.assert_array_equal(K, build_controller("lqr", "thesis").K)


def test_the_basin_tool_says_it_once_in_its_own_header(capfd):
    """--design thesis --set ...: the header names the hopper; no warning from the design."""
    from slom_mj import basin
    assert basin.main(["--design", "thesis", "--set", "m_b=3.3", "--engine", "reference", "--disturbance",
                       "UAN", "--workers", "1"]) in (0, None)
    out, err = capfd.readouterr()
    assert "hopper: m_b = 3.3, not the thesis's" in out
    assert "ThesisDesignWarning" not in err and "printed (A, B)" not in err, err


@pytest.mark.parametrize("redirect, words", [(">&-", "standard output is closed"),
                                             ("> /dev/full", "cannot write standard output")])
def test_a_benchmark_whose_standard_output_fails_says_so(redirect, words):
    """The benchmarks run as the tools do (`program.entry`): one line naming the file, status 2."""
    r = subprocess.run(f"{sys.executable} {ROOT / 'benchmarks' / 'ppo.py'} {redirect}", shell=True,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r
    assert r.stderr.strip().splitlines() == [f"ppo.py: error: {words}"
                                             + (" (No space left on device)" if "full" in redirect else
                                                ": the results would be lost (give it a file or a pipe)")]


def test_a_tool_with_standard_error_closed_gives_its_children_one():
    """2>&-: the tool's standard error is /dev/null, inherited by what it starts (glfw's
    library probe, a child, failed without one, and the viewer with it, silently)."""
    xvfb = shutil.which("xvfb-run")
    assert xvfb, "setup.sh installs xvfb (Debian's xvfb) for this test"
    r = subprocess.run(f"{xvfb} -a -s '-screen 0 800x600x24' {sys.executable} -m slom_mj.view --model "
                       "--keyframe stand --frames 5 2>&-", shell=True, capture_output=True, text=True,
                       timeout=300, env=dict(os.environ, MUJOCO_GL="glfw"))
    assert r.returncode == 0, r
    assert "stepped scene.xml from its keyframe 'stand' for 5 frames" in r.stdout
    child = subprocess.run([sys.executable, "-c", "import sys\nfrom slom_mj.program import entry\n"
                            "def main():\n    import subprocess\n"
                            "    return subprocess.run([sys.executable, '-c', 'import sys; "
                            "sys.exit(sys.stderr is None)']).returncode\n"
                            "sys.exit(entry(main))"], stderr=subprocess.DEVNULL, timeout=60,
                           preexec_fn=lambda: os.close(2))
    assert child.returncode == 0


@pytest.mark.parametrize("args, words", [((float("nan"),), "input ds=nan: must be a finite number of m"),
                                         ((0.05, float("inf")), "input tau=inf: must be a finite number of N m"),
                                         (("0.05",), "input ds='0.05': must be a finite number of m"),
                                         ((True,), "input ds=True: must be a finite number of m")])
def test_inputs_that_are_not_finite_numbers_are_refused_where_they_are_made(args, words):
    """As a State is: every use refused them already, but the Inputs itself held a NaN."""
    from slom_mj.stride import Inputs, StateError
    with pytest.raises(StateError) as exc:
        Inputs(*args)
    assert str(exc.value) == words
