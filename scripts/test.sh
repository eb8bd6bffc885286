#!/bin/sh
# Set up (scripts/setup.sh), run every test with ctest (arguments go to this ctest), then the
# sanitizer pass (scripts/test_sanitize.sh; HILORL_NO_SANITIZE=1 skips it).
set -eu
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j"${HILORL_JOBS:-2}" "$@"
if [ "${HILORL_NO_SANITIZE:-0}" != 1 ]; then
  start=$(date +%s)
  scripts/test_sanitize.sh
  echo "test: the sanitizer pass took $(( $(date +%s) - start )) s"
fi
