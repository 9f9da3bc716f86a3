#!/usr/bin/env bash
# A longer fuzzing run of tests/fuzz.rs (byte-mutating property tests of every file parser) than
# CI's 32 cases per parser. A crash found shrinks to a small mutation, which proptest keeps in
# tests/fuzz.proptest-regressions: fix it, and commit that file so the case stays a regression test.
#   bash scripts/fuzz.sh            10,000 cases per parser
#   bash scripts/fuzz.sh 100000     more
set -euo pipefail
cd "$(dirname "$0")/.."
PROPTEST_CASES=${1:-10000} cargo test --workspace --test fuzz -- --test-threads 2
