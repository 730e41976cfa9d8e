#!/bin/sh
# Make the virtual environment .venv (or the folder given) that the README's commands use.
#
# A stock Debian or Ubuntu Python refuses `pip install` into the system (PEP 668, "externally
# managed"); a virtual environment is the way round it. Those systems often lack the python3-venv
# package (no ensurepip): the environment is then made without its own pip and uses the system's
# pip (python3-pip), which installs into the environment. The environment sees the system's
# packages (--system-site-packages), so what is installed already is not downloaded again.
# Nothing is done when the environment exists.
set -eu
dir=${1:-.venv}
py=${PYTHON:-python3}
if [ -x "$dir/bin/python" ] && "$dir/bin/python" -m pip --version >/dev/null 2>&1; then
  exit 0
fi
if ! "$py" -m venv --system-site-packages "$dir" >/dev/null 2>&1; then
  "$py" -m venv --clear --without-pip --system-site-packages "$dir"
fi
if ! "$dir/bin/python" -m pip --version >/dev/null 2>&1; then
  echo "error: $dir has no pip: install python3-venv or python3-pip (apt-get install python3-venv)" >&2
  exit 1
fi
