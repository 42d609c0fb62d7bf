#!/usr/bin/env bash
# README command 1: install, build, and run the main job end to end on synthetic footage
# (hv demo: synthesise a capture, ingest it into a tile store, print the store summary).
# Extra arguments go to 'hv demo' (see 'build/hv demo --help').
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
./build/hv demo --dir hv-demo "$@"
