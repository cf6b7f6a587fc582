#!/usr/bin/env bash
# Runs the given command with an X display: the current one if DISPLAY is set, otherwise a
# private Xvfb server on a display number the server picks itself (-displayfd), so that
# parallel runs on one machine never share or race for a display (as `xvfb-run -a` can).
# Usage: scripts/with_display.sh COMMAND [ARG...]
set -euo pipefail
if [ -n "${DISPLAY:-}" ] || ! command -v Xvfb >/dev/null; then
  exec "$@"
fi
number_file="$(mktemp)"
Xvfb -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp 3>"${number_file}" >/dev/null 2>&1 &
xvfb_pid=$!
cleanup() { kill "${xvfb_pid}" 2>/dev/null || true; wait "${xvfb_pid}" 2>/dev/null || true; rm -f "${number_file}"; }
trap cleanup EXIT
for _ in $(seq 1 100); do
  [ -s "${number_file}" ] && break
  kill -0 "${xvfb_pid}" 2>/dev/null || { echo "[with_display] Xvfb failed to start" >&2; exit 1; }
  sleep 0.1
done
[ -s "${number_file}" ] || { echo "[with_display] Xvfb did not report a display within 10 s" >&2; exit 1; }
export DISPLAY=":$(head -n1 "${number_file}")"
set +e
"$@"
status=$?
exit "${status}"
