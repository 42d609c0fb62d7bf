#!/usr/bin/env bash
# README command 2 (and what CI runs): install, build, check the sources' layout
# (scripts/format.sh --check), run every test, then each libFuzzer harness for 30 s under
# ASan + UBSan (scripts/fuzz.sh).
# A throw-away local Slurm cluster (scripts/slurm-cluster.sh) is started for the farm
# test and stopped afterwards; where it cannot start, that test is skipped and says why.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
./scripts/format.sh --check
slurm_dir=$(mktemp -d /tmp/hv-slurm-XXXXXX)
if ./scripts/slurm-cluster.sh up "$slurm_dir"; then
  export SLURM_CONF="$slurm_dir/slurm.conf"
  trap './scripts/slurm-cluster.sh down "$slurm_dir"; rm -rf "$slurm_dir"' EXIT
else
  echo "test.sh: no local Slurm cluster; the farm test will be skipped" >&2
  ./scripts/slurm-cluster.sh down "$slurm_dir" || true
  rm -rf "$slurm_dir"
fi
ctest --test-dir build --output-on-failure --parallel "$(nproc)"
./scripts/fuzz.sh 30
