#!/usr/bin/env bash
# Run the test suite; pytest's "no tests collected" (exit 5) is a failure, not a pass.
set -uo pipefail
py="${1:-python3}"
shift || true
export XDG_CONFIG_HOME="${XDG_CONFIG_HOME:-$PWD/artifacts/xdg/config}"
export XDG_DATA_HOME="${XDG_DATA_HOME:-$PWD/artifacts/xdg/data}"
mkdir -p artifacts "$XDG_CONFIG_HOME" "$XDG_DATA_HOME"
"$py" -m pytest "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "error: pytest collected no tests" >&2
  exit 1
fi
exit "$rc"
