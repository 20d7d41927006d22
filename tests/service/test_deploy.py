"""deploy/: the systemd unit passes ``systemd-analyze verify``, the service
speaks sd_notify (READY=1 once up, STOPPING=1 on SIGTERM, exit 0) as a real
process under a NOTIFY_SOCKET, and the Dockerfile installs what exists."""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
UNIT = ROOT / "deploy" / "omniact.service"


def test_systemd_unit_verifies(tmp_path: Path) -> None:
    analyze = shutil.which("systemd-analyze")
    if analyze is None:
        pytest.skip("systemd-analyze is not installed")
    omniact = Path(sys.executable).with_name("omniact")
    assert omniact.exists()
    unit = tmp_path / "omniact.service"  # the unit as installed, pointing at this checkout's omniact
    unit.write_text(UNIT.read_text().replace("/opt/omniact/bin/omniact", str(omniact)))
    out = subprocess.run([analyze, "verify", str(unit)], capture_output=True, text=True, timeout=60)
    # systemd-analyze exits 0 on directives it ignores: any line about our unit is a finding.
    findings = [line for line in (out.stdout + out.stderr).splitlines() if unit.name in line]
    assert out.returncode == 0 and not findings, findings
    text = UNIT.read_text()
    assert "Type=notify" in text and "KillSignal=SIGTERM" in text


def test_dockerfile_copies_and_installs_what_exists() -> None:
    text = (ROOT / "deploy" / "Dockerfile").read_text()
    for src in re.findall(r"^COPY (\S+)", text, flags=re.M):
        assert (ROOT / src).exists(), src
    for plugin in re.findall(r"\./plugins/(\w+)", text):
        assert (ROOT / "plugins" / plugin / "pyproject.toml").exists(), plugin
    assert "OMNIACT_SERVE_TOKEN" in text and "--host\", \"0.0.0.0\"" in text


def test_serve_speaks_sd_notify_and_exits_0_on_sigterm(tmp_path: Path) -> None:
    pytest.importorskip("fastapi", reason="needs the serve extra")
    config = tmp_path / "bare.toml"
    config.write_text('[monitor]\nname = "none"\n[memory]\nbackend = "memory"\n')
    short = tempfile.mkdtemp(prefix="omniact-notify-")  # AF_UNIX paths are limited to about 100 bytes
    address = os.path.join(short, "notify.sock")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(address)
    sock.settimeout(90)
    proc = subprocess.Popen([sys.executable, "-m", "omniact_sdk.cli", "serve", "--config", str(config), "--port", "0",
                             "--runs-dir", str(tmp_path / "runs")], env={**os.environ, "NOTIFY_SOCKET": address},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ready = sock.recv(4096).decode()
        assert ready.startswith("READY=1") and "serving on 127.0.0.1:" in ready
        proc.send_signal(signal.SIGTERM)
        assert sock.recv(4096).decode() == "STOPPING=1"
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        sock.close()
        shutil.rmtree(short, ignore_errors=True)
    assert proc.returncode == 0, err[-2000:]
    assert "stopped" in out
