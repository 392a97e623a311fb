#!/usr/bin/env bash
# The example's report.html in a real browser: headless Chromium (Debian's package, installed if
# missing) through playwright-core (pinned in tools/browser/package-lock.json). Fails on any
# console or page error, any network request, or a 3D view that did not render the aggregate's
# colours (tools/browser/check_report.mjs). Usage: tools/browser_test.sh [REPORT.html]
set -euo pipefail
cd "$(dirname "$0")/.."
report="${1:-out/flocculation/report.html}"
test -f "$report" || { echo "browser test: $report not found (run the example first)" >&2; exit 2; }

if [ ! -x /usr/bin/chromium ]; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    else
        echo "browser test: /usr/bin/chromium is missing; install Debian's chromium package" >&2
        exit 1
    fi
fi
if ! command -v node >/dev/null; then
    echo "browser test: node (and npm) are needed" >&2
    exit 1
fi
(cd tools/browser && npm ci --no-audit --no-fund --silent)
node tools/browser/check_report.mjs "$report" target/browser
