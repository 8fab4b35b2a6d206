#!/usr/bin/env bash
# Installs the Debian/Ubuntu packages quatfeat builds with, and any extra packages named
# on the command line (e.g. scripts/fuzz.sh's clang), if any is missing.
# Runs apt-get directly as root, through sudo otherwise; says what to install when neither
# is possible. Usage: scripts/install-deps.sh [EXTRA_PACKAGE...]
set -euo pipefail

packages=(cmake ninja-build g++ libeigen3-dev libceres-dev libgtest-dev libgmock-dev
          libbenchmark-dev libcli11-dev nlohmann-json3-dev libbz2-dev libopenblas-serial-dev
          python3 python3-dev python3-venv python3-matplotlib python3-numpy
          clang-format clang-tidy "$@")

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "quatfeat: installing missing packages: ${missing[*]}"
if [ "$(id -u)" -eq 0 ]; then
  apt_get=(apt-get)
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
  apt_get=(sudo apt-get)
else
  echo "quatfeat: cannot install packages (not root, no password-less sudo). Run:" >&2
  echo "  sudo apt-get install ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
"${apt_get[@]}" update -qq
"${apt_get[@]}" install -y -qq --no-install-recommends "${missing[@]}"
