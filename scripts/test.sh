#!/bin/sh
# Set up (scripts/setup.sh), then run every test with ctest.
set -eu
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j"${HILORL_JOBS:-2}" "$@"
