#!/usr/bin/env bash
# Set up a fresh machine: the Debian packages offscreen rendering needs (EGL through Mesa's
# llvmpipe, or OSMesa), Xvfb (the interactive viewer's tests), a C compiler (the MuJoCo
# engine's C steps, built on first use) and Chromium (the report's page test); then
# a virtual environment in .venv with the project and its test extras (fast, render, dask,
# data) installed; last, the compiled parts are built (python -m slom_mj.warm), so that the
# first run of a tool does not compile.
set -euo pipefail
cd "$(dirname "$0")"
pkgs="libegl1 libegl-mesa0 libgbm1 libgl1-mesa-dri libosmesa6 xvfb xauth gcc libc6-dev chromium"
missing=""
for p in $pkgs; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
  else
    echo "setup.sh: missing Debian packages for rendering and the C callback:$missing (run as root to install)" >&2
  fi
fi
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -e ".[test]"
# compile the numba stride and MuJoCo's C callback now, not on the first run of a tool
.venv/bin/python -m slom_mj.warm
