#!/usr/bin/env bash
# Full (not --quick) verification of every registered problem: table on stdout,
# results/verification.json and one PNG per problem in results/.  About 10 min on 2 cores.
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p results
hydroelastic verify --json results/verification.json --plots results "$@" | tee results/verification.txt
