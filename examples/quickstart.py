# %% [markdown]
# # Quickstart
#
# The fixed point of the nominal gait on MuJoCo, its linear return map, a discrete LQR with
# the thesis's weights, a closed loop across a 3 cm step up, plots and a GIF of the hops.

# %%
"""A first session with slom_mj, in cells (# %%) that run as a script or in a notebook.

    MUJOCO_GL=egl python examples/quickstart.py [OUTPUT_FOLDER]     (default: out/quickstart)
    jupytext --to notebook examples/quickstart.py                   (then open it in Jupyter:
    pip install 'slom_mj[jupyter]' && jupyter lab examples/quickstart.ipynb)

In a notebook the plots and the video show inline, and the files go to the folder named
by the environment variable QUICKSTART_OUT (default: out/quickstart); nothing else is
written.

The fixed point of the nominal gait on MuJoCo -> its linear return map (A, B) ->
control.dlqr with the thesis's weights (3.7) -> a closed loop across a 3 cm step up ->
plots of the states and the input -> a GIF of the hops.
"""
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")       # offscreen rendering, before mujoco is imported

import control
import matplotlib

IN_NOTEBOOK = "ipykernel" in sys.modules     # a Jupyter kernel: inline plots, its own argv
if not IN_NOTEBOOK:
    matplotlib.use("Agg")                      # a script: figures to files only
import matplotlib.pyplot as plt
import numpy as np

import slom_mj
from slom_mj import render, thesis
from slom_mj.controllers import Design
from slom_mj.controllers.linear import StateFeedback

# the output folder: the script's argument; in a kernel (whose argv, -f FILE, is not ours)
# the environment variable QUICKSTART_OUT
if IN_NOTEBOOK:
    out = os.environ.get("QUICKSTART_OUT", os.path.join("out", "quickstart"))
else:
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join("out", "quickstart")
os.makedirs(out, exist_ok=True)

# %% The fixed point at Delta s = 0.05 m (Table 2.3) and the linear return map (2.20)
rmap, fp = slom_mj.nominal_fixed_point("mujoco")
lin = slom_mj.linearize(rmap, fp.x, fp.u)
print("fixed point [theta, ldot, thetadot]:", np.round(fp.x, 5))
print("A =\n", np.round(lin.A, 4), "\nB =", np.round(lin.B.ravel(), 4))
print("open-loop eigenvalues:", np.round(np.sort(lin.eigenvalues.real), 4))

# %% A discrete LQR on (A, B) with the weights of (3.7)
K, _, poles = control.dlqr(lin.A, lin.B, thesis.LQR_Q, thesis.LQR_R)
print("K =", np.round(np.ravel(K), 4), " closed-loop poles:", np.round(np.sort(np.real(poles)), 4))
lqr = StateFeedback(Design(lin.A, lin.B, fp.x, fp.u), K, name="my-lqr").require_stable()

# %% The closed loop across a 3 cm step up (UAN), on MuJoCo
result = slom_mj.run(rmap, lqr, fp.x, slom_mj.Terrain("UAN", 0.03), max_hops=60, trajectory=True)
print(f"{result.status} after {result.hops} hops (converged at hop {result.converged_at})")

# %% Plots: the states and the input against the hop
fig, axes = plt.subplots(4, 1, figsize=(6, 7), sharex=True)
for i, label in enumerate((r"$\theta$ (rad)", r"$\dot{l}$ (m/s)", r"$\dot{\theta}$ (rad/s)")):
    axes[i].plot(result.x[:, i], "o-", ms=3)
    axes[i].axhline(fp.x[i], color="grey", lw=0.8)
    axes[i].set_ylabel(label)
axes[3].step(np.arange(result.hops), result.u[:, 0], where="post")
axes[3].set_ylabel(r"$\Delta s$ (m)")
axes[3].set_xlabel("hop k")
fig.suptitle("LQR (3.7) on MuJoCo across a 3 cm step up")
fig.tight_layout()
fig.savefig(os.path.join(out, "closed_loop.png"))
if IN_NOTEBOOK:
    plt.show()

# %% The same run as a table (pandas), and as a GIF
print(result.to_dataframe()[["hop", "ds", "theta", "ldot", "thetadot", "status"]].head())
frames = render.render(result, width=320, height=240, fps=10, label="my-lqr, UAN +0.03 m")
render.write_video(os.path.join(out, "hops.gif"), frames, fps=10)
if IN_NOTEBOOK:
    import mediapy
    mediapy.show_video(frames, fps=10, codec="gif")
print("wrote", os.path.join(out, "closed_loop.png"), "and", os.path.join(out, "hops.gif"))
