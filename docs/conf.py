"""Sphinx configuration: the API reference from the docstrings (numpydoc sections, read by
napoleon), the user guide in Markdown (MyST) and the tutorials, which are the examples'
text notebooks executed at build time (myst-nb, through jupytext).

    python -m sphinx -W -b html docs out/docs
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")     # the tutorials render offscreen

project = "slom_mj"
author = "slom_mj developers"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax", "myst_nb"]
napoleon_google_docstring = False
napoleon_numpy_docstring = True
autodoc_member_order = "bysource"
autodoc_typehints = "none"            # the signatures show the defaults; the sections the types
default_role = "code"                 # `name` in a docstring is code, as the docstrings write it
nb_custom_formats = {".py": ["jupytext.reads", {"fmt": "py:percent"}]}
nb_execution_mode = "force"           # every tutorial runs at every build
nb_execution_timeout = 600
nb_execution_in_temp = True           # and writes nothing into the source tree
nb_execution_raise_on_error = True
exclude_patterns = ["_build", "conf.py"]
html_theme = "alabaster"
html_title = "slom_mj"
