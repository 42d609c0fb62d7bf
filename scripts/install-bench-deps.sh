#!/usr/bin/env bash
# Installs the peers hv_bench compares against and that hv itself does not need: PCL,
# for the graph_pcl workload (MinCutSegmentation beside hv's graph cut), and Open3D, for
# the open3d workload (its RGB-D chain beside hv's ingest, its KDTreeFlann beside
# nanoflann). Large (about 280 packages with VTK and Boost, 50 more for Open3D), so
# neither README command installs them. Debian 12 only; idempotent. Reconfigure
# afterwards (scripts/build.sh) to build the workloads.
set -euo pipefail
missing=()
for p in libpcl-dev libopen3d-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-bench-deps: libpcl-dev and libopen3d-dev present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends "${missing[@]}"
