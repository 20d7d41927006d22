#!/usr/bin/env bash
# Create .venv and install the SDK with every bundled plugin (editable), the
# test tools and, when run as root, the Debian packages the tests use.
# Safe to run again: it reinstalls only when a pyproject.toml changed.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
venv="$root/.venv"
py=${PYTHON:-python3}

log() { printf '[setup] %s\n' "$*" >&2; }

# -- system packages (Mosquitto for the MQTT tests, FFmpeg and an RTSP server for the camera tests) --
apt_pkgs=()
command -v mosquitto >/dev/null 2>&1 || [ -x /usr/sbin/mosquitto ] || apt_pkgs+=(mosquitto)
command -v espeak-ng >/dev/null 2>&1 || apt_pkgs+=(espeak-ng)
command -v sox >/dev/null 2>&1 || apt_pkgs+=(sox)
# A real MediaWiki for the encyclopedia tests (PHP's built-in server; micro-httpd only fills the package's web-server dependency).
[ -f /usr/share/mediawiki/maintenance/install.php ] && command -v php >/dev/null 2>&1 || \
  apt_pkgs+=(mediawiki php8.2-cli php8.2-cgi php8.2-sqlite3 micro-httpd)
# The camera tests' RTSP chain: FFmpeg pushes H.264 to a small RTSP server.
command -v ffmpeg >/dev/null 2>&1 || apt_pkgs+=(ffmpeg)
[ -x /usr/bin/rtsp-server-perl ] || apt_pkgs+=(rtsp-server-perl)
# The web console test of `omniact serve`: Debian's chromium and its WebDriver (Selenium drives them).
command -v chromium >/dev/null 2>&1 || apt_pkgs+=(chromium)
command -v chromedriver >/dev/null 2>&1 || apt_pkgs+=(chromium-driver)
if [ ${#apt_pkgs[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    log "installing ${apt_pkgs[*]} (apt)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null 2>&1 || true
    apt-get install -y -qq --no-install-recommends "${apt_pkgs[@]}" >/dev/null
  else
    log "not root: install ${apt_pkgs[*]} yourself (the MQTT, speech, RTSP and console tests are skipped without them)"
  fi
fi

# -- virtual environment -------------------------------------------------------
if [ ! -x "$venv/bin/python" ]; then
  log "creating $venv"
  "$py" -m venv "$venv"
fi
vpy="$venv/bin/python"

stamp="$venv/.omniact-installed"
shopt -s nullglob
want=$(cat pyproject.toml plugins/*/pyproject.toml scripts/setup.sh | sha256sum | cut -d" " -f1)
install_home_assistant() {
  # Home Assistant for the web tools' home_state tests: a venv of its own (HA pins its own
  # dependencies), about 3-5 minutes and 480 MB once. OMNIACT_SKIP_HA=1 skips it; a failed
  # install is only a warning (those tests then skip and say why).
  local ha="$root/.venv-ha"
  [ "${OMNIACT_SKIP_HA:-0}" = 1 ] && return 0
  [ -f "$ha/.omniact-ha-installed" ] && return 0
  log "installing Home Assistant into $ha (once)"
  rm -rf "$ha"
  if "$vpy" -m omniact_web_tools.testing.home_assistant install "$ha" >/dev/null; then
    touch "$ha/.omniact-ha-installed"
  else
    rm -rf "$ha"
    log "Home Assistant could not be installed: its tests will skip"
  fi
}

if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  log "environment up to date ($venv)"
  install_home_assistant
  exit 0
fi

log "installing build tools"
"$vpy" -m pip install -q --upgrade pip setuptools wheel
core_extras="test,cv,speech,nlu,serve"
targets=(-e ".[$core_extras]")
for dir in plugins/*/; do
  [ -f "$dir/pyproject.toml" ] || continue
  extras=$("$vpy" - "$dir/pyproject.toml" <<'PY'
import sys, tomllib
data = tomllib.load(open(sys.argv[1], "rb"))
extras = data.get("project", {}).get("optional-dependencies", {})
print(",".join(e for e in ("test", "sim") if e in extras))
PY
)
  if [ -n "$extras" ]; then targets+=(-e "${dir%/}[$extras]"); else targets+=(-e "${dir%/}"); fi
done
# torch, for the learned policy and the monitor's learned verdict model: the CPU build.
# A plain `torch` from PyPI is a CUDA build of several GB; on this kind of machine
# torch==2.13.0 is the CPU wheel in pip's find-links. Installed first so that every
# extra that asks for torch finds it satisfied. OMNIACT_SKIP_TORCH=1 skips it
# (those tests then skip and say why).
install_torch_cpu() {
  [ "${OMNIACT_SKIP_TORCH:-0}" = 1 ] && return 0
  "$vpy" -c "import torch" >/dev/null 2>&1 && return 0
  log "installing torch==${OMNIACT_TORCH_VERSION:-2.13.0} (CPU)"
  "$vpy" -m pip install -q "torch==${OMNIACT_TORCH_VERSION:-2.13.0}" || log "torch could not be installed: the learned-model tests will skip"
}
install_torch_cpu
# The monitor's learned verdict model (torch, tqdm) only on top of the CPU torch above, never a fresh one.
if "$vpy" -c "import torch" >/dev/null 2>&1; then targets[1]=".[$core_extras,monitor-learned]"; fi
log "installing ${targets[*]}"
"$vpy" -m pip install -q --no-build-isolation "${targets[@]}"
# LeRobot for plugins/lerobot (record, train and run a learned pick_and_place), CPU only.
# A plain `pip install lerobot` pulls a CUDA torch and pins huggingface-hub<0.36 and av<16,
# which would downgrade what transformers and the cameras plugin use here. So: lerobot's
# runtime deps at versions that keep those (datasets 5 instead of <5), then lerobot and
# torchvision without deps; pip check complains about lerobot's pins, lerobot runs.
# OMNIACT_SKIP_LEROBOT=1 skips it; a failure only warns (those tests then skip and say why).
install_lerobot_cpu() {
  [ "${OMNIACT_SKIP_LEROBOT:-0}" = 1 ] && return 0
  "$vpy" -c "import torch" >/dev/null 2>&1 || { log "no torch: LeRobot not installed, its tests will skip"; return 0; }
  if ! "$vpy" -c "import importlib.metadata as m; assert m.version('lerobot') == '0.4.4'" >/dev/null 2>&1; then
    log "installing lerobot==0.4.4 (CPU, without its CUDA pins)"
    "$vpy" -m pip install -q "draccus==0.10.0" "einops>=0.8" "datasets>=4" "accelerate>=1.10" "imageio>=2.34" \
        "diffusers>=0.27.2,<0.36" "deepdiff>=7" "pyserial>=3.5" "jsonlines>=4" "termcolor>=2.4" "gymnasium>=1.1.1,<2" \
      && "$vpy" -m pip install -q --no-deps lerobot==0.4.4 "torchvision==${OMNIACT_TORCHVISION_VERSION:-0.28.0}" \
      || { log "lerobot could not be installed: the omniact-lerobot tests will skip"; return 0; }
  fi
  # lerobot's own console scripts (lerobot-record, lerobot-eval with robot/env type omniact, found through
  # the lerobot_robot_omniact distribution) also need two of its runtime deps left out above: rerun-sdk
  # (lerobot-record imports it at start) and imageio's FFmpeg plugin (lerobot-eval writes its videos with it).
  if ! "$vpy" -c "import rerun, imageio_ffmpeg" >/dev/null 2>&1; then
    log "installing rerun-sdk and imageio-ffmpeg (for lerobot-record / lerobot-eval)"
    "$vpy" -m pip install -q "rerun-sdk>=0.24,<0.27" "imageio-ffmpeg>=0.5" \
      || log "rerun-sdk / imageio-ffmpeg could not be installed: the lerobot-record / lerobot-eval tests will skip"
  fi
  # That torchvision links CUDA: beside CPU torch `import torchvision` fails, and so does anything that
  # probes for it (transformers 5's PreTrainedModel, hence sentence-transformers). Where it fails, a .pth
  # line defines its two op schemas before the first torchvision import (omniact_lerobot/torchvision_ops.py).
  # The same line keeps `import lerobot.policies` (every lerobot-* script) working beside transformers 5,
  # whose GR00T model code it cannot import: where that fails too, the hook is written.
  local pth
  pth="$("$vpy" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")/zz-omniact-torchvision-ops.pth"
  if [ ! -f "$pth" ] && ! "$vpy" -c "import torchvision, lerobot.policies" >/dev/null 2>&1; then
    echo 'import importlib.util as u; u.find_spec("omniact_lerobot") and __import__("omniact_lerobot.torchvision_ops").torchvision_ops.install()' > "$pth"
    "$vpy" -c "import torchvision, lerobot.policies" >/dev/null 2>&1 || { rm -f "$pth"; log "torchvision or lerobot.policies does not import even with the start-up hook"; }
  fi
}
install_lerobot_cpu
echo "$want" > "$stamp"
install_home_assistant
log "done: $venv"
