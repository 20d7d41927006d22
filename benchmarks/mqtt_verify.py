"""Latency of a verified light command (publish -> state echo matched) on a
loopback Mosquitto, through the real ``control_light`` skill.

    python benchmarks/mqtt_verify.py [--quick] [--out benchmarks/results] [--url mqtt://...]

Without ``--url`` it starts its own Mosquitto on a free port (default config,
as CI runs it). Prints a table and writes ``mqtt_verify.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Optional


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    k = (len(ordered) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (k - lo)


def measure(url: str, n: int, warmup: int = 20, state_qos: int = 0) -> dict[str, Any]:
    from omniact_iot_mqtt.simulators import SimLight, SimulatedHome
    from omniact_iot_mqtt.skills.light import ControlLight, LightParams
    from omniact_sdk.actions import ResultCode
    from omniact_sdk.skills import SkillContext

    tag = f"bench{os.getpid()}"
    lights = [SimLight("Bench Light"), SimLight("Bench Zigbee Light", protocol="zigbee2mqtt")]
    for light in lights:
        light.state_qos = state_qos
    rows: dict[str, Any] = {}
    with SimulatedHome(url, lights, discovery_prefix=f"ha_{tag}", zigbee2mqtt_base_topic=f"z2m_{tag}"):
        ctx = SkillContext(settings={"mqtt": {"url": url, "discovery_prefix": f"ha_{tag}",
                                              "zigbee2mqtt_base_topic": f"z2m_{tag}"}})
        skill = ControlLight()
        try:
            for light in ("bench light", "bench zigbee light"):
                wall: list[float] = []
                verify: list[float] = []
                failures = 0
                for i in range(warmup + n):
                    params = LightParams(device=light, action="on", brightness=10 + i % 90)
                    t0 = time.perf_counter()
                    r = skill.execute(params, ctx)
                    dt = (time.perf_counter() - t0) * 1000
                    if i < warmup:
                        continue
                    if r.code is not ResultCode.OK:
                        failures += 1
                        continue
                    wall.append(dt)
                    verify.append(float(r.data["elapsed_ms"]))
                rows[light] = {
                    "n": len(wall), "failures": failures,
                    "median_ms": statistics.median(wall), "p95_ms": _percentile(wall, 0.95),
                    "max_ms": max(wall), "verify_median_ms": statistics.median(verify),
                    "verify_p95_ms": _percentile(verify, 0.95),
                }
        finally:
            ctx.resources["iot_mqtt.client"].close()
    return rows


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="50 commands per light instead of 500")
    ap.add_argument("--out", default="benchmarks/results", help="folder for mqtt_verify.json")
    ap.add_argument("--url", default=os.environ.get("OMNIACT_TEST_MQTT_URL"), help="broker to use")
    args = ap.parse_args(argv)
    n = 50 if args.quick else 500

    from omniact_iot_mqtt.mosquitto import MosquittoBroker

    # (name, device echo QoS, extra mosquitto.conf, commands); the last two show why
    # the simulators echo at QoS 0 and why production brokers want set_tcp_nodelay.
    scenarios = [("echo QoS 0, default broker", 0, "", n)]
    if not args.url:
        scenarios += [("echo QoS 1, default broker", 1, "", max(20, n // 10)),
                      ("echo QoS 1, set_tcp_nodelay", 1, "set_tcp_nodelay true", n)]
    target = 10.0
    table: list[dict[str, Any]] = []
    for label, qos, conf, count in scenarios:
        broker = None if args.url else MosquittoBroker(extra_config=conf).start()
        url = args.url or broker.url  # type: ignore[union-attr]
        try:
            for light, r in measure(url, count, state_qos=qos).items():
                table.append({"scenario": label, "light": light,
                              "protocol": "zigbee2mqtt" if "zigbee" in light else "homeassistant", **r})
        finally:
            if broker is not None:
                broker.cleanup()

    print(f"verified control_light, publish -> echo matched, wall time of the skill call ({n} commands)")
    print(f"{'scenario':<30}{'protocol':<15}{'n':>5}{'median ms':>11}{'p95 ms':>9}{'max ms':>9}{'fails':>7}")
    for r in table:
        print(f"{r['scenario']:<30}{r['protocol']:<15}{r['n']:>5}{r['median_ms']:>11.2f}{r['p95_ms']:>9.2f}"
              f"{r['max_ms']:>9.2f}{r['failures']:>7}")
    main_rows = [r for r in table if r["scenario"] == scenarios[0][0]]
    ok = all(r["median_ms"] < target and r["failures"] == 0 for r in main_rows)
    print(f"target: median < {target:g} ms ({scenarios[0][0]}) -> {'met' if ok else 'NOT met'}")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = {
        "benchmark": "mqtt_verify", "quick": args.quick, "broker": args.url or "mosquitto (own, on loopback)",
        "commands_per_light": n, "target_median_ms": target, "target_met": ok,
        "python": platform.python_version(), "machine": platform.machine(), "results": table,
        "when": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    (out / "mqtt_verify.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out / 'mqtt_verify.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
