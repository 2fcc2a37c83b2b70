#!/usr/bin/env bash
# The browser test of `ratchet serve` (serve.test.mjs), as ctest runs it:
#   tests/browser/run.sh RATCHET SRCDIR WORKDIR
# Installs nothing: scripts/setup.sh installs Chromium (Debian's `chromium`) and runs `npm ci` here.
# Fails with one line saying what is missing.
set -euo pipefail
if [ $# -ne 3 ]; then
  echo "usage: tests/browser/run.sh RATCHET SRCDIR WORKDIR" >&2
  exit 2
fi
ratchet=$1 src=$2 work=$3
here=$src/tests/browser
chromium=${RATCHET_CHROMIUM:-/usr/bin/chromium}

missing() {
  echo "browser test: $1 (scripts/setup.sh test installs it)" >&2
  exit 1
}
[ -x "$ratchet" ] || missing "no ratchet executable at $ratchet"
[ -x "$chromium" ] || missing "Chromium is not installed ($chromium; apt-get install chromium)"
command -v node > /dev/null || missing "Node.js is not installed (node not on PATH)"
[ -f "$here/node_modules/playwright-core/package.json" ] ||
  missing "playwright-core is not installed in $here/node_modules (cd $here && npm ci)"

exec node "$here/serve.test.mjs" --ratchet "$ratchet" --src "$src" --work "$work" --chromium "$chromium"
