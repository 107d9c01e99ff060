#!/usr/bin/env bash
# Run a command (`dvc repro`) against one Prefect API server on loopback, started here and
# stopped when the command ends. Without it every stage's flow starts (and stops) a
# temporary server of its own: ~10 s a stage, ~4 min over the default repro's 23 stages.
# The server keeps its database in .prefect/ (PREFECT_HOME), where a temporary server
# would, so the report stage reads the same flow-run history either way.
# A PREFECT_API_URL already set (a server of your own) is used as it is.
set -euo pipefail
cd "$(dirname "$0")/.."
# in a log (CI, nohup) no carriage-return progress bars: transformers' and huggingface_hub's
# tqdm bars ("Loading weights") obey this; the stages' own progress is whole lines anyway
[ -t 1 ] || export HF_HUB_DISABLE_PROGRESS_BARS=1 TQDM_DISABLE=1   # no carriage-return bars in a log (tqdm: the GGUF loader)
if [ -n "${PREFECT_API_URL:-}" ]; then
  exec "$@"
fi
PY=.venv/bin/python
export PREFECT_HOME="${PREFECT_HOME:-$PWD/.prefect}" PREFECT_SERVER_ANALYTICS_ENABLED=false \
  PREFECT_UI_ENABLED=false DO_NOT_TRACK=1 PREFECT_SERVER_LOGGING_LEVEL=WARNING
mkdir -p "$PREFECT_HOME"
port=$("$PY" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
.venv/bin/prefect server start --host 127.0.0.1 --port "$port" --no-services > "$PREFECT_HOME/server.log" 2>&1 &
server=$!
stop_server() {
  kill "$server" 2>/dev/null || return 0
  for _ in $(seq 20); do kill -0 "$server" 2>/dev/null || return 0; sleep 0.5; done
  kill -9 "$server" 2>/dev/null || true
}
trap stop_server EXIT
if ! "$PY" - "$port" "$server" <<'PYEOF'
import os, sys, time, urllib.request
port, pid = sys.argv[1], int(sys.argv[2])
deadline = time.monotonic() + 120
while time.monotonic() < deadline:
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/health", timeout=2) as r:
            sys.exit(0 if r.status == 200 else 1)
    except OSError:
        try:
            os.kill(pid, 0)
        except OSError:
            sys.exit(1)
        time.sleep(0.5)
sys.exit(1)
PYEOF
then
  echo "with_prefect_server: the Prefect server did not start (see $PREFECT_HOME/server.log)" >&2
  exit 1
fi
export PREFECT_API_URL="http://127.0.0.1:$port/api"
"$@"
