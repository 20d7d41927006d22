#!/usr/bin/env bash
# The test command: set up, start the services the tests need (Mosquitto on a
# loopback port), run pytest, stop the services. Extra arguments go to pytest.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh || exit 1
# shellcheck disable=SC1091
source scripts/services.sh
start_services
trap stop_services EXIT

export MUJOCO_GL=${MUJOCO_GL:-egl}
export HF_HUB_OFFLINE=1
.venv/bin/python -m pytest "$@"
rc=$?
if [ "$rc" = 5 ]; then
  echo "[test] pytest collected no tests" >&2
  rc=0
fi
exit "$rc"
