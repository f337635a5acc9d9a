#!/usr/bin/env bash
# GET /v1/jobs/{id} per second (wrk, loopback) while both workers compute,
# on SQLite and on PostgreSQL; `tbis serve --workers 2` in both cases.
set -euo pipefail
bin=${TBIS_BIN:-target/release/tbis}
pg=${TBIS_TEST_POSTGRES_URL:?}
psql -q "$pg" -c 'DROP DATABASE IF EXISTS reads' -c 'CREATE DATABASE reads' 2>/dev/null
long='{"bridge":{"model":"beam","beam":{"elements_per_span":16}},"irregularity":{"kind":"none"},"train":{"cars":2},"analysis":{"dx":0.002,"lead_in":1900,"lead_out":1900},"outputs":{"every":50}}'
tmp=$(mktemp -d)
for db in "sqlite://$tmp/t.db" "${pg%/*}/reads"; do
    RUST_LOG=warn "$bin" serve --addr 127.0.0.1:18183 --workers 2 --database-url "$db" 2>"$tmp/s.log" & s=$!
    sleep 1.5
    for _ in 1 2 3 4; do
        id=$(curl -s -H 'content-type: application/json' -d "$long" http://127.0.0.1:18183/v1/jobs | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
    done
    sleep 1
    echo "== ${db%%:*}: $(curl -s http://127.0.0.1:18183/healthz)"
    wrk -t2 -c16 -d5s "http://127.0.0.1:18183/v1/jobs/$id" | grep -E "Requests/sec|Latency"
    kill $s; wait $s 2>/dev/null || true
done
rm -rf "$tmp"
