#!/usr/bin/env bash
# Run one benchmark or analysis of bench/snapbot_bench from any shell:
#   scripts/bench.sh bench_gym --quick
#   scripts/bench.sh            (lists them)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if (($# == 0)) || [[ $1 == -h || $1 == --help ]]; then
  echo "usage: $0 MODULE [ARGS...]; modules:" >&2
  for f in "$ROOT"/bench/snapbot_bench/*.py; do
    n=$(basename "$f" .py); [[ $n == __init__ ]] || echo "  $n" >&2
  done
  exit 2
fi
source "$ROOT/scripts/env.sh"
module=$1; shift
[[ -f "$ROOT/bench/snapbot_bench/$module.py" ]] || { echo "bench: no module $module (scripts/bench.sh lists them)" >&2; exit 2; }
exec python -m "snapbot_bench.$module" "$@"
