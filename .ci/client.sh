#!/usr/bin/env bash
# Generates the Python client from openapi.yaml (PyPI openapi-python-client)
# and runs .ci/client.py with it against a running server.
#   usage: .ci/client.sh HOST:PORT
set -euo pipefail
addr=${1:?usage: $0 HOST:PORT}
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# --meta none: the package alone, no pyproject (nothing is installed).
(cd "$work" && openapi-python-client generate --path "$root/openapi.yaml" \
    --meta none --output-path tbis_client) >"$work/generate.log" 2>&1 || {
    cat "$work/generate.log"
    echo "client: generating the client failed" >&2
    exit 1
}
# The generator only warns about what it leaves out: the SVG and YAML
# responses. Anything else (a dropped model or operation) is a defect.
if grep -q "Unable to process schema\|Failure to process" "$work/generate.log"; then
    cat "$work/generate.log"
    echo "client: the generator dropped part of openapi.yaml" >&2
    exit 1
fi
PYTHONPATH="$work" python3 "$root/.ci/client.py" "http://$addr"
