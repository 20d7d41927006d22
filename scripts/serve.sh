#!/usr/bin/env bash
# The embedded default as a long-running service: set up, then `omniact serve`
# on 127.0.0.1:8420 (the web console is http://localhost:8420/). Ctrl-C or
# SIGTERM stops it cleanly (devices halted, memory closed). Extra arguments go
# to `omniact serve` (e.g. --port 0, --config FILE).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl}
export HF_HUB_OFFLINE=1
# Open the console once it answers, where a desktop can (xdg-open); otherwise the URL is printed.
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && command -v xdg-open >/dev/null 2>&1; then
  ( for _ in $(seq 1 240); do
      if python3 -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8420/livez', timeout=1)" 2>/dev/null; then
        xdg-open http://localhost:8420/ >/dev/null 2>&1; break
      fi
      sleep 0.5
    done ) &
fi
exec .venv/bin/omniact serve --config embedded --log-format text "$@"
