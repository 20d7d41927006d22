# omniact serve in a container, on the embedded default (or your deployment file).
#   docker build -f deploy/Dockerfile -t omniact .
#   docker run --rm -p 127.0.0.1:8420:8420 -e OMNIACT_SERVE_TOKEN=... omniact
# Inside the container the service binds 0.0.0.0, so it needs a bearer token
# (it refuses to start without one); publish the port on loopback as above.
FROM python:3.11-slim-bookworm

# Mosquitto for a real broker, espeak-ng for speech, Mesa's EGL for MuJoCo's offscreen rendering.
RUN apt-get update && apt-get install -y --no-install-recommends \
        mosquitto espeak-ng libegl1 libgl1 libgles2 libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*

RUN useradd --system --create-home --home-dir /var/lib/omniact omniact
WORKDIR /opt/omniact
COPY pyproject.toml README.md ./
COPY omniact_sdk ./omniact_sdk
COPY plugins ./plugins
RUN pip install --no-cache-dir ".[serve,cv,speech,nlu]" \
        ./plugins/iot_mqtt ./plugins/web_tools ./plugins/sim_mujoco ./plugins/bench ./plugins/mcp

USER omniact
ENV MUJOCO_GL=egl OMNIACT_RUNS_DIR=/var/lib/omniact/runs XDG_DATA_HOME=/var/lib/omniact
EXPOSE 8420
# Liveness is /livez; readiness (broker round trip, devices, monitor) is /readyz.
HEALTHCHECK --interval=15s --timeout=5s --start-period=120s \
    CMD python -c "import urllib.request,sys; sys.exit(urllib.request.urlopen('http://127.0.0.1:8420/livez', timeout=4).status != 200)"
STOPSIGNAL SIGTERM
ENTRYPOINT ["omniact", "serve", "--host", "0.0.0.0", "--port", "8420"]
CMD ["--config", "embedded"]
