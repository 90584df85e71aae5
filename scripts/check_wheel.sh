#!/usr/bin/env bash
# Check the wheel: build it from the sources, install it in a fresh virtual environment outside the checkout (CPU
# torch first, as scripts/install.sh does), and from a folder outside the checkout run the main job
# (eadrl replay), one road episode (eadrl evaluate) and the EADRL_DATA_DIR override. A non-editable install must
# find its scenario, nets, hyper-parameters and bundled model in the package (eadrl/_data).
# Usage: scripts/check_wheel.sh        (EADRL_KEEP_CHECK=1 keeps the temporary folder and says where it is)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd -P)"
work="$(cd "$(mktemp -d "${TMPDIR:-/tmp}/eadrl-wheel-check.XXXXXX")" && pwd -P)"
case "$work/" in "$repo/"*) echo "check_wheel: $work is inside the checkout $repo" >&2; exit 2 ;; esac
cleanup() { if [ -n "${EADRL_KEEP_CHECK:-}" ]; then echo "check_wheel: kept $work"; else rm -rf "$work"; fi; }
trap cleanup EXIT
started=$SECONDS
step() { echo "check_wheel: $* ($((SECONDS - started)) s)"; }
fail() { echo "check_wheel: FAILED: $*" >&2; exit 1; }
export MPLBACKEND=Agg PYTHONHASHSEED=0
unset EADRL_DATA_DIR

# The sources as git sees them: tracked and untracked files, ignored ones left out (no runs/, build/ or caches).
mkdir "$work/src"
(cd "$repo" && git ls-files -z -co --exclude-standard | while IFS= read -r -d '' f; do [ -e "$f" ] && printf '%s\0' "$f"; done |
  tar -c --null -T -) | tar -x -C "$work/src"

python3 -m venv "$work/venv"
py="$work/venv/bin/python"
"$py" -m pip install --quiet "torch==2.13.0"
step "fresh venv with torch 2.13.0 in $work/venv"
"$py" -m pip wheel --quiet --no-deps --wheel-dir "$work/dist" "$work/src"
wheel="$(ls "$work"/dist/eadrl-*.whl)"
# The wheel carries the data folders and nothing but the package: no tests, runs or caches.
data_files="$("$py" "$repo/scripts/wheel_contents.py" "$wheel")" || fail "wheel contents"
step "built $(basename "$wheel"), $(($(stat -c %s "$wheel") / 1024)) KiB, $data_files data files in eadrl/_data"
"$py" -m pip install --quiet "$wheel"
step "installed the wheel and its dependencies"

mkdir "$work/elsewhere"
cd "$work/elsewhere"
where='from eadrl.data_paths import DATA_ROOT; print(DATA_ROOT)'
root="$("$py" -c "$where")"
site="$("$py" -c 'import pathlib, sysconfig; print(pathlib.Path(sysconfig.get_paths()["purelib"]).resolve())')"
[ "$root" = "$site/eadrl/_data" ] || fail "data root $root, expected $site/eadrl/_data"
"$work/venv/bin/eadrl" replay --out runs/ebg --quiet
for file in ebg_suite.json trajectories.png timeseries.png steps.csv episodes.csv; do
  [ -s "runs/ebg/$file" ] || fail "eadrl replay wrote no runs/ebg/$file"
done
grep -q '"policy": "EADRL:models/eadrl_singapore_ebg.zip"' runs/ebg/ebg_suite.json || fail "replay did not use the bundled model"
step "main job (eadrl replay --out runs/ebg, the bundled model checked against SHA256SUMS) in $PWD"
"$work/venv/bin/eadrl" evaluate --policy idm-mobil --suite road-highway --episodes 1 --out runs/road --quiet >/dev/null
[ -s runs/road/metrics.json ] || fail "eadrl evaluate wrote no runs/road/metrics.json"
step "road episode (eadrl evaluate --suite road-highway --episodes 1)"

cp -r "$root" "$work/own_data"
[ "$(EADRL_DATA_DIR="$work/own_data" "$py" -c "$where")" = "$work/own_data" ] || fail "EADRL_DATA_DIR not used"
if EADRL_DATA_DIR="$work/nowhere" "$py" -c "$where" 2>"$work/error.txt"; then fail "EADRL_DATA_DIR=$work/nowhere accepted"; fi
grep -q "DataFolderError: EADRL_DATA_DIR=$work/nowhere: looked in" "$work/error.txt" || fail "$(tail -1 "$work/error.txt")"
step "EADRL_DATA_DIR: a copy of the data is used, a folder without it is refused:"
tail -1 "$work/error.txt"
cd "$repo"
trap - EXIT
cleanup  # the fresh venv (torch, SUMO): removing it can take minutes on a busy disk
echo "check_wheel: ok ($((SECONDS - started)) s with the clean-up)"
