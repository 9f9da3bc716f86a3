#!/usr/bin/env bash
# Source this (`. scripts/cargo-target.sh`) to get, in $GLAD_TARGET, the directory cargo builds
# into: `cargo metadata`'s `target_directory`, which honours CARGO_TARGET_DIR, `build.target-dir`
# in a cargo config and the workspace's default `target/`. The scripts find the binaries under
# "$GLAD_TARGET/debug" or "$GLAD_TARGET/release" instead of assuming ./target.
#   bash scripts/cargo-target.sh   prints it
GLAD_TARGET=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." &&
  cargo metadata --format-version 1 --no-deps 2>/dev/null |
  sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p') || true
if [ -z "${GLAD_TARGET:-}" ]; then
  echo "cargo-target: \`cargo metadata\` gave no target directory (is cargo on PATH?)" >&2
  return 1 2>/dev/null || exit 1
fi
export GLAD_TARGET
if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  echo "$GLAD_TARGET"
fi
