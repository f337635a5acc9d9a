#!/usr/bin/env bash
# The web page in headless Chromium against the built server (.ci/page_test.py).
#   usage: .ci/page.sh [BINARY] [SCREENSHOT_DIR]
# Installs what is missing: Debian `chromium` (apt) and PyPI `playwright`
# and `pyyaml`. Playwright drives the system Chromium by its path; it never
# downloads a browser (`playwright install` is not run).
set -euo pipefail
cd "$(dirname "$0")/.."
binary=${1:-target/release/tbis}
[[ -x "$binary" ]] || cargo build --release --bin tbis
if ! command -v chromium >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
python3 -c 'import playwright, yaml' 2>/dev/null ||
    python3 -m pip install --quiet --disable-pip-version-check playwright pyyaml
CHROMIUM=$(command -v chromium) exec python3 .ci/page_test.py "$binary" "${@:2}"
