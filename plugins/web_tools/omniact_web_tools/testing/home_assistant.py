"""A real Home Assistant on loopback, from its own virtual environment (it is
heavy and pins its own dependencies, so it never shares the SDK's): the
``demo`` integration, onboarding done through the API the frontend uses, and
optionally the MQTT integration on a given broker (set up by config flow, as
a user does in the UI).

Install one (about 3 minutes, 480 MB)::

    python -m omniact_web_tools.testing.home_assistant install .venv-ha

It runs with ``--skip-pip``: the requirements Home Assistant would otherwise
download at its first start are installed up front, so a test run talks to
nothing but loopback.
"""

from __future__ import annotations

import json
import socket
import subprocess
import time
import urllib.error
import urllib.parse
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Optional

CONFIG = """homeassistant:
  name: OmniAct test home
  latitude: 52.52
  longitude: 13.405
  elevation: 34
  unit_system: metric
  time_zone: Europe/Berlin
  country: DE
  currency: EUR
http:
  server_host: 127.0.0.1
  server_port: {port}
onboarding:
config:
demo:
logger:
  default: warning
"""
CLIENT_ID = "http://127.0.0.1/"
#: The newest Home Assistant for Python 3.11 (2024.2 needs 3.12; the simulated lights need 2025.3, i.e. 3.13).
HA_VERSION = "2024.1.6"
#: What 2024.1.6 installs at its first start for demo, onboarding, config and mqtt (found by starting it
#: without --skip-pip), plus python-dateutil, which its calendar integration imports but its package omits.
HA_REQUIREMENTS = (
    "python-dateutil", "Pillow==10.1.0", "SQLAlchemy==2.0.23", "fnv-hash-fast==0.5.0", "ha-ffmpeg==3.1.0",
    "hassil==1.5.1", "home-assistant-intents==2024.1.2", "mutagen==1.47.0", "numpy==1.26.0", "paho-mqtt==1.6.1",
    "psutil-home-assistant==0.0.1", "pyotp==2.8.0", "PyQRCode==1.2.1", "PyTurboJPEG==1.7.1", "janus==1.0.0",
)


@dataclass
class HomeAssistant:
    url: str
    token: str
    version: str
    config_dir: Path
    proc: subprocess.Popen
    log_start: int = 0  # offset in home-assistant.log where this run began
    info: dict[str, Any] = field(default_factory=dict)

    def api(self, method: str, path: str, body: Any = None, timeout: float = 30) -> Any:
        data = json.dumps(body).encode() if body is not None else None
        req = urllib.request.Request(f"{self.url}{path}", data=data, method=method, headers={
            "Authorization": f"Bearer {self.token}", "Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=timeout) as resp:
            return json.loads(resp.read() or b"null")

    def log(self) -> str:
        path = self.config_dir / "home-assistant.log"
        return path.read_text(encoding="utf-8", errors="replace")[self.log_start:] if path.exists() else ""

    def log_lines(self, level: str = "ERROR") -> list[str]:
        return [line for line in self.log().splitlines() if f" {level} " in line]

    def add_mqtt(self, host: str, port: int) -> dict[str, Any]:
        """The MQTT integration on ``host:port``, by config flow."""
        flow = self.api("POST", "/api/config/config_entries/flow", {"handler": "mqtt", "show_advanced_options": False})
        result = self.api("POST", f"/api/config/config_entries/flow/{flow['flow_id']}", {"broker": host, "port": port})
        if result.get("type") != "create_entry":
            raise RuntimeError(f"the MQTT config flow did not finish: {result}")
        return result


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ha_version(python: str) -> str:
    out = subprocess.run([python, "-c", "import homeassistant.const as c; print(c.__version__)"],
                         capture_output=True, text=True, timeout=60)
    if out.returncode != 0:
        raise RuntimeError(f"{python} has no homeassistant: {out.stderr.strip()[-200:]}")
    return out.stdout.strip()


def _post_form(url: str, fields: dict[str, str]) -> Any:
    req = urllib.request.Request(url, data=urllib.parse.urlencode(fields).encode(), method="POST",
                                 headers={"Content-Type": "application/x-www-form-urlencoded"})
    with urllib.request.urlopen(req, timeout=30) as resp:
        return json.loads(resp.read())


def _post_json(url: str, body: Any, token: Optional[str] = None) -> Any:
    headers = {"Content-Type": "application/json", **({"Authorization": f"Bearer {token}"} if token else {})}
    req = urllib.request.Request(url, data=json.dumps(body).encode(), method="POST", headers=headers)
    with urllib.request.urlopen(req, timeout=30) as resp:
        return json.loads(resp.read() or b"null")


def _wait_up(url: str, proc: subprocess.Popen, timeout: float) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"Home Assistant exited with {proc.returncode}")
        try:
            with urllib.request.urlopen(f"{url}/api/onboarding", timeout=2) as resp:
                if resp.status == 200:
                    return
        except (urllib.error.URLError, ConnectionError, TimeoutError):
            pass
        time.sleep(0.5)
    raise RuntimeError(f"Home Assistant did not answer on {url} within {timeout:.0f}s")


def onboard(url: str) -> str:
    """Create the owner as the onboarding screen does; return an access token."""
    user = _post_json(f"{url}/api/onboarding/users", {"client_id": CLIENT_ID, "name": "Owner", "username": "owner",
                                                       "password": "owner-password-1", "language": "en"})
    token = _post_form(f"{url}/auth/token", {"grant_type": "authorization_code", "code": user["auth_code"],
                                              "client_id": CLIENT_ID})["access_token"]
    # The remaining steps are left undone: "core_config" adds the met.no weather
    # integration, which would reach the internet; the REST API needs none of them.
    return token


def start(python: str, folder: Path, *, timeout: float = 240) -> HomeAssistant:
    version = ha_version(python)
    port = _free_port()
    config_dir = folder / "ha-config"
    config_dir.mkdir(parents=True, exist_ok=True)
    (config_dir / "configuration.yaml").write_text(CONFIG.format(port=port), encoding="utf-8")
    log = config_dir / "home-assistant.log"
    log_start = log.stat().st_size if log.exists() else 0
    out = open(folder / "hass.stdout", "ab")
    proc = subprocess.Popen([python, "-m", "homeassistant", "-c", str(config_dir), "--skip-pip"], stdout=out,
                            stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        _wait_up(url, proc, timeout)
        token = onboard(url)
    except Exception:
        proc.kill()
        raise
    return HomeAssistant(url, token, version, config_dir, proc, log_start)


def stop(ha: HomeAssistant) -> None:
    ha.proc.terminate()
    try:
        ha.proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        ha.proc.kill()


def running(python: str, folder: Path) -> Iterator[HomeAssistant]:
    ha = start(python, folder)
    try:
        yield ha
    finally:
        stop(ha)


def install(venv: Path) -> Path:
    """Create ``venv`` with Home Assistant and the requirements its test setup loads; return its python."""
    import sys

    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", f"homeassistant=={HA_VERSION}", *HA_REQUIREMENTS],
                   check=True)
    return python


if __name__ == "__main__":
    import sys

    if len(sys.argv) != 3 or sys.argv[1] != "install":
        raise SystemExit("usage: python -m omniact_web_tools.testing.home_assistant install VENV_DIR")
    print(install(Path(sys.argv[2])))
