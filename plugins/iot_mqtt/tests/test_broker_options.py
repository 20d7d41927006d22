"""Username/password (from an environment variable), TLS, and the embedded
amqtt broker."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from omniact_iot_mqtt.mosquitto import MosquittoBroker
from omniact_iot_mqtt.simulators import SimLight, SimulatedHome
from omniact_sdk.actions import ResultCode

pytestmark = pytest.mark.mqtt


@pytest.fixture
def auth_broker(own_broker: MosquittoBroker) -> MosquittoBroker:
    tool = shutil.which("mosquitto_passwd")
    if tool is None:
        pytest.skip("mosquitto_passwd is not installed (Debian package mosquitto)")
    own_broker.stop()
    pw = own_broker.folder / "passwd"
    subprocess.run([tool, "-b", "-c", str(pw), "agent", "s3cret"], check=True, capture_output=True)
    pw.chmod(0o644)
    own_broker.extra_config = f"allow_anonymous false\npassword_file {pw}"
    return own_broker.start()


def test_password_from_env_connects_and_wrong_one_is_unavailable(auth_broker, topics, make_ctx, call,
                                                                 settings_for, monkeypatch):
    home = SimulatedHome(auth_broker.url, [SimLight("Hall Light")], username="agent", password="s3cret",
                         **topics).start()
    try:
        monkeypatch.setenv("OMNIACT_TEST_MQTT_PASSWORD", "s3cret")
        ctx = make_ctx(settings_for(auth_broker.url, topics, username="agent",
                                    password_env="OMNIACT_TEST_MQTT_PASSWORD"))
        assert call(ctx, "control_light", device="hall light", action="on").code is ResultCode.OK

        bad = make_ctx(settings_for(auth_broker.url, topics, username="agent", password="nope",
                                    connect_timeout=0.5))
        r = call(bad, "control_light", device="hall light", action="on")
        assert r.code is ResultCode.UNAVAILABLE and "refused" in r.message

        unset = make_ctx(settings_for(auth_broker.url, topics, username="agent", password_env="NO_SUCH_VAR_X"))
        r = call(unset, "control_light", device="hall light", action="on")
        assert r.code is ResultCode.UNAVAILABLE and "NO_SUCH_VAR_X" in r.message
    finally:
        home.stop()


def _make_certs(folder: Path) -> tuple[Path, Path, Path]:
    openssl = shutil.which("openssl")
    if openssl is None:
        pytest.skip("openssl is not installed")
    ca_key, ca, key, csr, cert = (folder / n for n in ("ca.key", "ca.crt", "srv.key", "srv.csr", "srv.crt"))
    ext = folder / "ext.cnf"
    ext.write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    run = lambda *a: subprocess.run([openssl, *a], check=True, capture_output=True)  # noqa: E731
    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-subj", "/CN=omniact test CA",
        "-keyout", str(ca_key), "-out", str(ca))
    run("req", "-newkey", "rsa:2048", "-nodes", "-subj", "/CN=127.0.0.1", "-keyout", str(key), "-out", str(csr))
    run("x509", "-req", "-in", str(csr), "-CA", str(ca), "-CAkey", str(ca_key), "-CAcreateserial", "-days", "1",
        "-extfile", str(ext), "-out", str(cert))
    for p in folder.iterdir():
        p.chmod(0o644)
    return ca, cert, key


def test_tls_broker_with_ca_file(own_broker: MosquittoBroker, topics, make_ctx, call, settings_for):
    own_broker.stop()
    ca, cert, key = _make_certs(own_broker.folder)
    own_broker.extra_config = f"cafile {ca}\ncertfile {cert}\nkeyfile {key}"
    own_broker.start()
    url = own_broker.url.replace("mqtt://", "mqtts://")
    home = SimulatedHome(url, [SimLight("Porch Light")], ca_file=str(ca), **topics).start()
    try:
        ctx = make_ctx(settings_for(url, topics, ca_file=str(ca)))
        r = call(ctx, "control_light", device="porch light", action="on", brightness=55)
        assert r.code is ResultCode.OK, r.message
        plain = make_ctx(settings_for(own_broker.url, topics, connect_timeout=0.5))  # no TLS: refused
        assert call(plain, "control_light", device="porch light", action="on").code is ResultCode.UNAVAILABLE
    finally:
        home.stop()


def test_embedded_broker_serves_the_default_home(make_ctx, call):
    pytest.importorskip("amqtt", reason="the 'embedded' extra (amqtt) is not installed")
    from omniact_iot_mqtt.embedded import EmbeddedBroker

    with EmbeddedBroker() as broker, SimulatedHome(broker.url) as home:
        ctx = make_ctx({"mqtt": {"url": broker.url}})
        r = call(ctx, "control_light", device="entrance light", action="on", brightness=70)
        assert r.code is ResultCode.OK, r.message
        assert call(ctx, "set_home_mode", device="water heater", option_text="55°C").code is ResultCode.OK
        assert home["water heater"].state["option"] == "55°C"


def test_no_url_starts_the_embedded_broker(make_ctx, call):
    pytest.importorskip("amqtt", reason="the 'embedded' extra (amqtt) is not installed")
    from omniact_iot_mqtt.hub import MqttHub

    ctx = make_ctx({"mqtt": {"embedded_port": 0}})
    hub = MqttHub.from_context(ctx)
    assert hub.embedded is not None and hub.url == hub.embedded.url
    with SimulatedHome(hub.url, [SimLight("Demo Light")]):
        r = call(ctx, "control_light", device="demo light", action="on")
        assert r.code is ResultCode.OK, r.message
