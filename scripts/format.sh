#!/usr/bin/env bash
# Lays out every C++ source as .clang-format says (Google style, 100 columns), with
# clang-format 14, Debian 12's (another version lays some lines out differently).
#   scripts/format.sh          rewrite the files in place
#   scripts/format.sh --check  change nothing; list the files that differ and fail if any
#                              does (scripts/test.sh runs this)
set -euo pipefail
cd "$(dirname "$0")/.."
fmt=clang-format-14
command -v "$fmt" >/dev/null || { echo "format.sh: $fmt is missing (scripts/install-deps.sh installs it)" >&2; exit 2; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files -co --exclude-standard -- '*.cpp' '*.h')
else
  mapfile -t files < <(find ingest store ops render jobs tests bench -name '*.cpp' -o -name '*.h' | sort)
fi
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    if ! "$fmt" --style=file "$f" | cmp -s - "$f"; then
      echo "format.sh: $f is not laid out as .clang-format says (run scripts/format.sh)" >&2
      bad=$((bad + 1))
    fi
  done
  [ "$bad" -eq 0 ] || { echo "format.sh: $bad of ${#files[@]} files differ" >&2; exit 1; }
  echo "format.sh: all ${#files[@]} C++ files laid out as .clang-format says"
else
  "$fmt" --style=file -i "${files[@]}"
  echo "format.sh: ${#files[@]} C++ files laid out"
fi
