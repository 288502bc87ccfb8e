#!/usr/bin/env bash
# Set up everything asmplan needs on a fresh machine; quick no-op when already done.
#   - the system libraries open3d loads (libusb-1.0, libgomp), and those VTK's offscreen
#     rendering of the report's step pictures loads (libX11, libXrender; Mesa's EGL and its
#     software rasteriser llvmpipe: no display, no GPU), via apt-get when missing
#   - a virtual environment in .venv holding exactly requirements.lock (every package,
#     direct and transitive, pinned with hashes), then asmplan itself, editable, with no
#     second resolution; the result is checked against the lock (scripts/check_lock.py)
# The venv is rebuilt from scratch whenever requirements.lock or pyproject.toml changes.
# Moving the lock forward is scripts/lock.sh's job (a tested commit of its own).
# Sourced by scripts/demo.sh and scripts/test.sh.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

need_apt=()
# read the cache once: `ldconfig -p | grep -q` fails under pipefail when grep stops early
libs=$(ldconfig -p 2>/dev/null || true)
grep -q 'libusb-1.0.so.0' <<<"$libs" || need_apt+=(libusb-1.0-0)
grep -q 'libgomp.so.1' <<<"$libs" || need_apt+=(libgomp1)
grep -q 'libX11.so.6' <<<"$libs" || need_apt+=(libx11-6)
grep -q 'libXrender.so.1' <<<"$libs" || need_apt+=(libxrender1)
grep -q 'libEGL.so.1' <<<"$libs" || need_apt+=(libegl1)
grep -q 'libGL.so.1' <<<"$libs" || need_apt+=(libgl1)  # VTK's GL loader (glad) opens it beside libEGL
grep -q 'libEGL_mesa.so.0' <<<"$libs" || need_apt+=(libegl-mesa0)
ls /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so >/dev/null 2>&1 || need_apt+=(libgl1-mesa-dri)
sudo_=""; [ "$(id -u)" -eq 0 ] || sudo_="sudo"
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "bootstrap: installing system packages: ${need_apt[*]}" >&2
  $sudo_ apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive $sudo_ apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi
# ASMPLAN_APT_BACKGROUND: more Debian packages (scripts/test.sh: the programs some tests run)
# installed in the background while the venv is built below; the caller waits for
# ASMPLAN_APT_PID, whose log is ASMPLAN_APT_LOG. One apt-get at a time: it starts after the
# install above has finished.
ASMPLAN_APT_PID=""
if [ -n "${ASMPLAN_APT_BACKGROUND:-}" ]; then
  echo "bootstrap: installing in the background: $ASMPLAN_APT_BACKGROUND" >&2
  ASMPLAN_APT_LOG=$(mktemp "${TMPDIR:-/tmp}/asmplan-apt.XXXXXX")
  # shellcheck disable=SC2086  # a list of package names
  ( { [ ${#need_apt[@]} -gt 0 ] || $sudo_ apt-get update -qq; } &&
    DEBIAN_FRONTEND=noninteractive $sudo_ apt-get install -y -qq --no-install-recommends $ASMPLAN_APT_BACKGROUND
  ) >"$ASMPLAN_APT_LOG" 2>&1 &
  ASMPLAN_APT_PID=$!
fi

py=${ASMPLAN_PYTHON:-}
if [ -z "$py" ]; then
  for c in python3.11 python3; do
    if command -v "$c" >/dev/null && "$c" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then py=$c; break; fi
  done
fi
[ -n "$py" ] || { echo "bootstrap: Python 3.11 is required (set ASMPLAN_PYTHON)" >&2; exit 1; }

lock=requirements.lock
stamp=.venv/.asmplan-installed
want=$(cat pyproject.toml "$lock" | sha256sum | cut -d' ' -f1)
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "bootstrap: creating .venv from $lock (first time takes a few minutes)" >&2
  rm -rf .venv
  "$py" -m venv .venv
  # wheels only, every file's hash checked, no dependency resolution: exactly the lock
  .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps --require-hashes \
    --only-binary :all: -r "$lock"
  .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation \
    --no-index -e .
  .venv/bin/python scripts/check_lock.py --lock "$lock" --python .venv/bin/python
  echo "$want" > "$stamp"
fi
# numba's on-disk cache of the exact planner's compiled A* (planner/_kernels.py, next to it in
# planner/__pycache__): compiled here (about a minute) whenever it is not there or is stale (numba
# keys it by the file's contents and the CPU), so no planning run or test pays for it; a
# check otherwise (0.5 s). Without it planning still works (the Python search runs, same answers).
if ! .venv/bin/python -c 'import sys; from asmplan.planner.compiled import cache_ready; sys.exit(0 if cache_ready() else 1)' 2>/dev/null; then
  .venv/bin/python -m asmplan.planner.compiled --warm >&2 ||
    echo "bootstrap: the compiled A* is unavailable; the exact planner runs its Python search" >&2
fi
