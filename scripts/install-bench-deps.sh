#!/usr/bin/env bash
# Installs the peers hv_bench compares against and that hv itself does not need: PCL,
# for the graph_pcl workload (MinCutSegmentation beside hv's graph cut). Large (about 280
# packages with VTK and Boost), so neither README command installs it. Debian 12 only;
# idempotent. Reconfigure afterwards (scripts/build.sh) to build the workload.
set -euo pipefail
if dpkg-query -W -f='${Status}' libpcl-dev 2>/dev/null | grep -q "install ok installed"; then
  echo "install-bench-deps: libpcl-dev present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends libpcl-dev
