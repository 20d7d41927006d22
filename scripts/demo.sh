#!/usr/bin/env bash
# The main job on the embedded default: set up, then `omniact demo`
# (simulated UR5e desk and home, simulated smart home on an embedded MQTT
# broker, offline web tools, offline planner). Extra arguments go to the demo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl}
exec .venv/bin/omniact demo "$@"
