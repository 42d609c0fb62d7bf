#!/usr/bin/env bash
# Installs everything hv needs to build, test and run, from Debian 12 packages only.
# Idempotent: packages already present are skipped by apt, and nothing is installed
# when every package is already there (no network needed then).
set -euo pipefail

PACKAGES=(
  cmake ninja-build g++ pkg-config ccache
  libopenvdb-dev libboost-iostreams-dev libdraco-dev libopenexr-dev libopenimageio-dev
  libtbb-dev libcgal-dev libtinyobjloader-dev libeigen3-dev
  nlohmann-json3-dev libtomlplusplus-dev libcli11-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev     # the libFuzzer harnesses under ASan + UBSan (scripts/fuzz.sh)
  clang-format-14              # the layout check (scripts/format.sh --check)
  libcpp-httplib-dev           # hv serve
  libmaxflow-dev libnanoflann-dev libzstd-dev zlib1g-dev libdeflate-dev libpng-dev libjpeg62-turbo-dev
  openimageio-tools
  ffmpeg                       # MP4s of rendered sequences (optional at run time)
  chromium fonts-dejavu-core   # the browser test of hv serve's page (tests/browser), headless
)

# The browser test's driver: puppeteer-core from npm, pinned by tests/browser's lock file.
# It drives the chromium above and downloads no browser of its own.
browser_driver() {
  [ -d tests/browser/node_modules/puppeteer-core ] && return 0
  if ! command -v npm >/dev/null; then
    $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends npm
  fi
  echo "install-deps: npm ci in tests/browser (puppeteer-core)"
  npm ci --prefix tests/browser --no-audit --no-fund --loglevel=error
}

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

cd "$(dirname "$0")/.."
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  browser_driver
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
# --no-install-recommends: recommends would add ~42 desktop packages (GL, GTK, Qt) we never use.
$SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends "${missing[@]}"
browser_driver
