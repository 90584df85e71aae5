#!/usr/bin/env bash
# Every classical baseline on every evaluation suite of its world, and the bundled EADRL model on the sea suites,
# then one report of all of them (RESULTS.md, "Classical baselines on the evaluation suites").
# Usage: scripts/evaluate_baselines.sh [OUT] [sea|road|all]   (default: runs/baselines all); an evaluation that
# finished before (its metrics.json is there) is not rerun.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/baselines}"
worlds="${2:-all}"
eadrl="${EADRL_VENV:-.venv}/bin/eadrl"
if [[ "$worlds" == "sea" || "$worlds" == "all" ]]; then
  for suite in sea-encounters imazu ebg; do
    for policy in los pp apf colregs-rules models/eadrl_singapore_ebg.zip; do
      name="$(basename "$policy" .zip)"
      model_class=()
      [[ "$policy" == *.zip ]] && model_class=(--algorithm EADRL)
      [[ -f "$out/$suite/$name/metrics.json" ]] ||  # finished before: not rerun
        "$eadrl" evaluate --policy "$policy" "${model_class[@]}" --suite "$suite" --out "$out/$suite/$name" --quiet
    done
  done
fi
if [[ "$worlds" == "road" || "$worlds" == "all" ]]; then
  for suite in road-highway road-bends road-intersections road-adverse; do
    for policy in sumo idm-mobil keep-lane follow-lane; do
      [[ -f "$out/$suite/$policy/metrics.json" ]] ||
        "$eadrl" evaluate --policy "$policy" --suite "$suite" --out "$out/$suite/$policy" --quiet
    done
  done
fi
"$eadrl" report "$out" --out "$out/report" --quiet
