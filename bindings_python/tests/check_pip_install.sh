#!/bin/sh
# pip installs the package offline from the CMake build into a fresh virtual environment, and the
# installed package finds its own copy of the runtime and the plugins.
# Usage: check_pip_install.sh PYTHON SOURCE_DIR BUILD_DIR WORK_DIR
set -eu
python=$1 src=$2 build=$3 work=$4
rm -rf "$work"
mkdir -p "$work/tree/bindings_python"
# A copy of the package's sources, so that pip's in-tree build writes nothing into the repository.
cp "$src/CMakeLists.txt" "$work/tree/"
cp -r "$src/bindings_python/setup.py" "$src/bindings_python/pyproject.toml" "$src/bindings_python/hilorl" "$work/tree/bindings_python/"
# The system's pip run inside the venv installs into it (no copy of pip needed there).
"$python" -m venv --system-site-packages --without-pip "$work/venv"
HILORL_BUILD_DIR="$build" "$work/venv/bin/python" -m pip install -q --no-build-isolation --no-index "$work/tree/bindings_python"
cd "$work"
"$work/venv/bin/python" - "$work/venv" <<'PY'
import sys
import numpy as np
import hilorl
venv = sys.argv[1]
assert hilorl.__file__.startswith(venv), hilorl.__file__
files = {c["file"] for c in hilorl.plugins()}
assert files and all(f.startswith(venv + "/lib/") and "/hilorl/lib/hilorl/plugins/" in f for f in files), files
env = hilorl.make("env.highway")
obs, info = env.reset(seed=0)
obs, reward, terminated, truncated, info = env.step(np.zeros(2))
print("installed:", hilorl.__file__, len(files), "plugin files")
PY
