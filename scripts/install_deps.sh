#!/usr/bin/env bash
# Installs the Debian packages of the given groups (see debian-packages.txt) that are
# missing; does nothing (and touches no network) when all are present.
# Usage: scripts/install_deps.sh [build] [core] [test] [bench] [eval]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
groups=("$@")
[ ${#groups[@]} -eq 0 ] && groups=(build core test)

wanted=()
while read -r group pkg; do
  [[ -z "${group}" || "${group}" == \#* ]] && continue
  for g in "${groups[@]}"; do
    [[ "${g}" == "${group}" ]] && wanted+=("${pkg}")
  done
done < "${here}/debian-packages.txt"

missing=()
for pkg in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "${pkg}" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("${pkg}")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "[install_deps] installing: ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "[install_deps] need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
