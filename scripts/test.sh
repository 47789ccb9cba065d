#!/usr/bin/env bash
# The test command: set up (installs everything on first use), then the whole
# suite with pytest. Extra arguments go to pytest, e.g. scripts/test.sh -k grp
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
source "$ROOT/scripts/env.sh"
cd "$ROOT"
exec python -m pytest "$@"
