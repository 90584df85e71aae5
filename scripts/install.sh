#!/usr/bin/env bash
# Install eadrl into a virtual environment (default .venv): CPU torch first, then the package.
# Usage: scripts/install.sh          # the package and its runtime dependencies
#        scripts/install.sh test     # plus the test and lint tools
#        scripts/install.sh docs     # plus the documentation tools (scripts/docs.sh); "test docs" for both
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${EADRL_VENV:-.venv}"
names=()
for extra in "$@"; do
  case "$extra" in
    test | docs) names+=("$extra") ;;
    *) echo "usage: scripts/install.sh [test] [docs]" >&2; exit 2 ;;
  esac
done
extras=""
if [ "${#names[@]}" -gt 0 ]; then extras="[$(IFS=,; echo "${names[*]}")]"; fi
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
# CPU build of torch first, so no multi-GB CUDA build is pulled in by a plain 'torch' requirement.
"$venv/bin/python" -m pip install --quiet "torch==2.13.0"
"$venv/bin/python" -m pip install --quiet -e ".${extras}"
echo "eadrl installed in $venv"
