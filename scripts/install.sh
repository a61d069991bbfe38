#!/usr/bin/env bash
# Installs every system and Python dependency of mrg-pipeline on a fresh Debian 12 machine
# (run as root, or with sudo available). Idempotent: safe to re-run.
#
#   bash scripts/install.sh            # system packages + .venv with the package and test extras
#
# System: Mesa's software Vulkan driver (lavapipe) >= 24.3 from bookworm-backports, because
# SAPIEN needs VK_KHR_external_semaphore_fd (bookworm's Mesa 22.3 fails with "failed to find a
# rendering device"); Xvfb + xwd + ImageMagick to look at the Rerun viewer headless.
# Python: torch==2.13.0 first (the CPU build; an unpinned torch pulls a multi-GB CUDA build),
# then the project, then opencv-python-headless in place of the opencv-python that sapien pulls.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive

if ! dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null | grep -qE '^(2[4-9]|[3-9][0-9])\.'; then
  codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-bookworm}")
  if [ "$codename" = "bookworm" ] && ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
    uris=""
    if [ -f /etc/apt/sources.list.d/debian.sources ]; then
      uris=$(awk '/^URIs:/ && $2 !~ /security/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources)
    fi
    if [ -z "$uris" ] && [ -f /etc/apt/sources.list ]; then
      uris=$(awk '/^deb / && $0 !~ /security/ {print $2; exit}' /etc/apt/sources.list)
    fi
    uris=${uris:-http://deb.debian.org/debian}
    printf 'Types: deb\nURIs: %s\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' "$uris" \
      | $SUDO tee /etc/apt/sources.list.d/bookworm-backports.sources >/dev/null
  fi
  $SUDO apt-get update -qq
  if [ "$codename" = "bookworm" ]; then
    $SUDO apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers libvulkan1 >/dev/null
  else
    $SUDO apt-get install -y -qq mesa-vulkan-drivers libvulkan1 >/dev/null
  fi
fi
for pkg in xvfb x11-apps imagemagick libgl1 libegl1; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "ok installed" || missing="${missing:-} $pkg"
done
if [ -n "${missing:-}" ]; then
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq $missing >/dev/null
fi

PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
. .venv/bin/activate
python -m pip install -q --upgrade pip
python -m pip install -q "torch==2.13.0"
python -m pip install -q -e ".[test]"
# sapien depends on opencv-python; both wheels own the cv2 folder, so remove both and put the
# headless one back alone.
python -m pip uninstall -y -q opencv-python opencv-python-headless >/dev/null 2>&1 || true
python -m pip install -q --no-deps "opencv-python-headless>=4.9,<6"
python -c "import cv2, sapien, mink, ray, rerun, scipy, torch; print('install ok: cv2', cv2.__version__, '| sapien', sapien.__version__, '| torch', torch.__version__, '| rerun', rerun.__version__, '| ray', ray.__version__)"
