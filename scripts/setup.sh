#!/usr/bin/env bash
# Idempotent set-up of a fresh machine of this kind: system packages, .venv, pip packages,
# the project itself (editable) and DVC. Safe to run again; fast when nothing changed.
set -euo pipefail
cd "$(dirname "$0")/.."

# SAPIEN renders on the CPU through Mesa's lavapipe Vulkan driver, Mesa 25 or newer only
# (Debian 12's own Mesa 22 lacks a feature SAPIEN needs): on Debian 12 it comes from
# bookworm-backports.
mesa_version=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true)
if [ ! -f /usr/share/vulkan/icd.d/lvp_icd.json ] || ! dpkg --compare-versions "${mesa_version:-0}" ge 25; then
  if [ "$(id -u)" != 0 ]; then
    echo "setup: SAPIEN needs mesa-vulkan-drivers >= 25 (have ${mesa_version:-none}); rerun as root" >&2
    exit 1
  fi
  . /etc/os-release
  suite=()
  if [ "${VERSION_CODENAME:-}" = bookworm ]; then
    printf '%s\n' "Types: deb" "URIs: http://deb.debian.org/debian" "Suites: bookworm-backports" \
      "Components: main" "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg" \
      > /etc/apt/sources.list.d/bookworm-backports.sources
    suite=(-t bookworm-backports)
  fi
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${suite[@]}" mesa-vulkan-drivers libvulkan1
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
# Reinstall only when the requirements changed since the last successful install.
stamp=.venv/.requirements.sha256
want=$(cat requirements.txt requirements-nodeps.txt pyproject.toml | sha256sum | cut -d' ' -f1)
# The venv must be byte-compiled: where PYTHONDONTWRITEBYTECODE is set (it is on this
# machine and in CI) Python caches nothing itself, and an uncompiled venv made every stage's
# imports ~20 s slower (36 s against 15-18 s for stages/baseline.py's): the gaps between
# stages doubled, 17 to 37 s, ~6 min over a repro. pip compiles file by file on one core
# (about 1.5 of the set-up's minutes), so it installs uncompiled and compileall does it on
# every core. Like pip, it skips the files that do not compile (vendored Python 2 tests).
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  pip=(.venv/bin/python -m pip install --quiet --no-compile)
  "${pip[@]}" --upgrade pip
  "${pip[@]}" -r requirements.txt
  "${pip[@]}" --no-deps -r requirements-nodeps.txt
  "${pip[@]}" --no-deps -e .
  .venv/bin/python -m compileall -qq -j 0 .venv/lib >/dev/null || true
  echo "$want" > "$stamp"
fi
