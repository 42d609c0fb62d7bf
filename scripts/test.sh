#!/usr/bin/env bash
# README command 2 (and what CI runs): install, build, and run every test.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)"
