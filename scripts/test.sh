#!/usr/bin/env bash
# Run the whole test suite (the README's test command runs this through 'make test').
# Starts the services the tests need (a ROS master on loopback) and stops them afterwards.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
VENV="${VENV:-$here/.venv}"
export MPLBACKEND=Agg
export PYTHONHASHSEED=0
cleanup() { :; }
if [ -f scripts/services.sh ]; then
    # shellcheck source=/dev/null
    source scripts/services.sh   # defines start_services/stop_services
    start_services
    cleanup() { stop_services; }
fi
trap cleanup EXIT
set +e
"$VENV/bin/python" -m pytest "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "test: pytest collected no tests" >&2
fi
exit "$rc"
