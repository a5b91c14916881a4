#!/usr/bin/env bash
# Installs what the build and the tests need, skipping what is already there. Sourced by main.sh and test.sh.
# Needs: Debian, root (or sudo), the Rust toolchain and Python 3.11.
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export REPO_ROOT="$repo_root"

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

# fmi-sys generates its FMI 2.0 bindings with bindgen, which needs libclang; the test fixture FMU needs a C
# compiler (gcc is on the machine; cc is checked for all the same).
need_apt=()
# (libclang-cpp, which some images carry, is not what bindgen loads: look for libclang.so itself.)
if ! ls /usr/lib/llvm-*/lib/libclang.so >/dev/null 2>&1; then
  need_apt+=(libclang-dev)
fi
command -v cc >/dev/null 2>&1 || need_apt+=(gcc)
# The suite's plots draw their text with DejaVu Sans.
[ -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || need_apt+=(fonts-dejavu-core)
python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need_apt+=(python3-venv)
# Ecos (ecospy, one of the masters the SSP and enumeration tests run our FMUs in) links Intel's TBB. (Asked of
# dpkg, not of ldconfig's cache, which a fresh install does not always refresh at once.)
dpkg-query -W -f='${Status}' libtbb12 2>/dev/null | grep -q 'ok installed' || need_apt+=(libtbb12)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing ${need_apt[*]}"
  as_root apt-get update -qq
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

# A cold build and every test fill several GB (target/ and .venv): say so before a tool fails half-way with
# "No space left on device".
free_kib="$(df -Pk "$repo_root" | awk 'NR == 2 { print $4 }')"
want_kib=$((10 * 1024 * 1024))
if [ -n "$free_kib" ] && [ "$free_kib" -lt "$want_kib" ] && [ ! -d "$repo_root/target/debug" ]; then
  echo "setup: warning: only $((free_kib / 1024)) MiB free on the disk of $repo_root; a cold build and every" \
    "test need about 10 GiB (target/ and .venv)" >&2
fi

# The Python side: fmpy (pinned) and the FMU Manipulation Toolbox, in a project-local virtual environment.
venv="$repo_root/.venv"
requirements="$repo_root/tests/python/requirements.txt"
stamp="$venv/.requirements.sha256"
want="$(sha256sum "$requirements" | cut -d' ' -f1)"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: creating the Python environment in .venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --no-cache-dir --disable-pip-version-check -r "$requirements"
  echo "$want" > "$stamp"
fi
export PATH="$venv/bin:$PATH"
