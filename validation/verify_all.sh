#!/usr/bin/env bash
# Full (not --quick) verification of every registered problem: table on stdout,
# results/verification.json and one PNG per problem in results/.  About 75 min on 2 cores
# (cylinder-slamming alone about 40; docs/verification.md lists each problem's time).
# Exits non-zero when a verification module fails to import (its problems would be missing from the
# run: exit 1), and when any metric fails or any problem crashes (hydroelastic verify's exit 4; with
# pipefail, tee does not hide it).
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p results
if hydroelastic verify --list 2>&1 >/dev/null | grep "failed to import" >&2; then
    echo "verify_all.sh: a verification module failed to import" >&2
    exit 1
fi
hydroelastic verify --json results/verification.json --plots results "$@" | tee results/verification.txt
