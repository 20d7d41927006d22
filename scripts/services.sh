# Sourced by scripts/test.sh and the benchmarks: start and stop the local
# services (a Mosquitto broker on 127.0.0.1) and export where they listen.

_mosq_bin() {
  command -v mosquitto 2>/dev/null || { [ -x /usr/sbin/mosquitto ] && echo /usr/sbin/mosquitto; }
}

_free_port() {
  python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()'
}

start_services() {
  local bin port dir
  bin=$(_mosq_bin) || true
  if [ -z "${bin:-}" ]; then
    echo "[services] mosquitto not installed: MQTT tests will be skipped" >&2
    return 0
  fi
  port=${OMNIACT_TEST_MQTT_PORT:-$(_free_port)}
  dir=$(mktemp -d)
  chmod 755 "$dir"
  cat > "$dir/mosquitto.conf" <<CONF
listener $port 127.0.0.1
allow_anonymous true
persistence false
log_dest stderr
log_type error
CONF
  "$bin" -c "$dir/mosquitto.conf" >"$dir/mosquitto.log" 2>&1 &
  OMNIACT_MOSQUITTO_PID=$!
  OMNIACT_MOSQUITTO_DIR=$dir
  for _ in $(seq 1 100); do
    if python3 -c "import socket,sys; s=socket.socket(); s.settimeout(0.2); sys.exit(s.connect_ex(('127.0.0.1',$port)))" 2>/dev/null; then
      break
    fi
    sleep 0.05
  done
  export OMNIACT_TEST_MQTT_URL="mqtt://127.0.0.1:$port"
  export OMNIACT_MOSQUITTO_BIN="$bin" OMNIACT_MOSQUITTO_PID OMNIACT_MOSQUITTO_DIR
  echo "[services] mosquitto pid $OMNIACT_MOSQUITTO_PID on 127.0.0.1:$port" >&2
}

stop_services() {
  if [ -n "${OMNIACT_MOSQUITTO_PID:-}" ]; then
    kill "$OMNIACT_MOSQUITTO_PID" 2>/dev/null || true
    wait "$OMNIACT_MOSQUITTO_PID" 2>/dev/null || true
    rm -rf "${OMNIACT_MOSQUITTO_DIR:-}"
    unset OMNIACT_MOSQUITTO_PID
  fi
}
