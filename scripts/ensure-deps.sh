#!/usr/bin/env bash
# Installs the Debian packages the build, the tests and the plots need, when they are missing.
# Usage: scripts/ensure-deps.sh
set -euo pipefail

need=()
command -v check_urdf >/dev/null 2>&1 || need+=(liburdfdom-tools)
[ -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || need+=(fonts-dejavu-core)
command -v ip >/dev/null 2>&1 || need+=(iproute2)
# OpenCV (the image-edge estimator) and libclang (the opencv crate generates its bindings).
dpkg -s libopencv-dev >/dev/null 2>&1 || need+=(libopencv-dev)
dpkg -s libclang-dev >/dev/null 2>&1 || need+=(libclang-dev)
command -v clang >/dev/null 2>&1 || need+=(clang)
command -v pkg-config >/dev/null 2>&1 || need+=(pkg-config)
# DDS Security (RustDDS's security feature links the system OpenSSL; make keystore runs openssl).
dpkg -s libssl-dev >/dev/null 2>&1 || need+=(libssl-dev)
command -v openssl >/dev/null 2>&1 || need+=(openssl)
# Headless Chromium and its WebDriver for the teleop assist page's browser tests.
command -v chromium >/dev/null 2>&1 || need+=(chromium)
command -v chromedriver >/dev/null 2>&1 || need+=(chromium-driver)

if [ ${#need[@]} -gt 0 ]; then
  echo "installing missing Debian packages: ${need[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "error: cargo not found; install a Rust toolchain (1.89 or newer) with rustup, then run make again" >&2
  exit 1
fi
