#!/usr/bin/env bash
# One topic per module (issue 14): fails, naming them, if any module of tiltgain/ is over
# 450 lines. Run by .ci/run and by the pre-commit hook of the same name.
set -euo pipefail
cd "$(dirname "$0")/.."
long=$(find tiltgain -name '*.py' -exec awk 'END { if (NR > 450) print FILENAME ": " NR " lines" }' {} \;)
if [[ -n "$long" ]]; then
  printf 'modules over 450 lines (split them by topic):\n%s\n' "$long" >&2
  exit 1
fi
