#!/usr/bin/env bash
# Build the documentation site to docs/_build/html (open docs/_build/html/index.html from disk), warnings as errors.
# Every page is read afresh (-E), so a warning in any of them fails the build. Needs the docs extra:
#   scripts/install.sh docs && scripts/docs.sh
# Extra arguments go to sphinx-build (e.g. -j 1).
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${EADRL_VENV:-.venv}"
if [ ! -x "$venv/bin/sphinx-build" ]; then
  echo "docs: $venv/bin/sphinx-build not found; install the docs extra with: scripts/install.sh docs" >&2
  exit 2
fi
started=$SECONDS
rm -rf docs/_autosummary  # the API stubs, regenerated from the modules there are now
MPLBACKEND=Agg "$venv/bin/sphinx-build" -b html -E -W --keep-going -q docs docs/_build/html "$@"
pages=$(find docs/_build/html -name '*.html' -not -path '*/_modules/*' | wc -l)
echo "docs: docs/_build/html/index.html, $pages pages, $((SECONDS - started)) s"
