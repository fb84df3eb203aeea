#!/usr/bin/env bash
# Set up everything inei and its tests need on a fresh Debian machine (run as root, or with sudo).
#   Debian packages: Mesa (OSMesa + EGL, the OpenGL oracle and benchmark peer), LLVM 19 (Mitsuba 3's
#   llvm_ad_rgb variant), Chromium (the browser tests of the gallery and the explorer).
#   Python packages: inei itself (editable) with its test extras.
#   Then it compiles the kernels that the README's renders use (numba keeps them next to the sources),
#   so that the first render starts at once.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(libosmesa6 libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libllvm19 chromium chromium-driver fonts-dejavu-core fonts-ipafont-gothic)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
if command -v apt-get >/dev/null 2>&1; then
    missing=()
    for package in "${APT_PACKAGES[@]}"; do
        dpkg -s "$package" >/dev/null 2>&1 || missing+=("$package")
    done
    if [ "${#missing[@]}" -gt 0 ]; then
        $SUDO apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
    fi
else
    echo "setup: apt-get not found; install these yourself: ${APT_PACKAGES[*]}" >&2
fi

python3 -m pip install -q --disable-pip-version-check -e '.[test]'

# Warm the kernel cache: small renders of the README's scenes compile the same kernels as full ones.
warm="$(mktemp -d)"
trap 'rm -rf "$warm"' EXIT
echo "setup: compiling the kernels (once; about half a minute on 2 cores)"
python3 -m inei render examples/phong_vs_blinn.toml -o "$warm/local.png" --size 64x32
python3 -m inei render examples/cornell_box.toml -o "$warm/path.png" --size 16x16
echo "setup: done"
