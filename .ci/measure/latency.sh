#!/usr/bin/env bash
# Submit -> running latency on an idle worker: API and worker as separate
# processes on PostgreSQL (LISTEN/NOTIFY wake-up), and one `serve` on SQLite.
set -euo pipefail
bin=${TBIS_BIN:-target/release/tbis}
pg=${TBIS_TEST_POSTGRES_URL:?}
base=${pg%/*}
psql -q "$pg" -c 'DROP DATABASE IF EXISTS latency' -c 'CREATE DATABASE latency'
url="$base/latency"
spec='{"bridge":{"model":"beam","beam":{"elements_per_span":16}},"irregularity":{"kind":"none"},"train":{"cars":2},"analysis":{"dx":0.5,"lead_in":10,"lead_out":10}}'
run() { # $1 = label, then the API's address, then pids to kill
    local addr=$1
    for _ in $(seq 1 20); do
        id=$(curl -s -H 'content-type: application/json' -d "$spec" "http://$addr/v1/jobs" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
        while [[ $(curl -s "http://$addr/v1/jobs/$id" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])') != succeeded ]]; do sleep 0.05; done
        sleep 0.3   # the worker is idle again, waiting
    done
}
tmp=$(mktemp -d)
RUST_LOG=info "$bin" serve --addr 127.0.0.1:18181 --workers 0 --database-url "$url" 2>"$tmp/api.log" & api=$!
RUST_LOG=info "$bin" worker --workers 1 --database-url "$url" 2>"$tmp/w.log" & w=$!
sleep 1.5
run 127.0.0.1:18181
psql -At "$url" -c "SELECT 'postgres, separate worker process: submit->running ms avg ' || round(avg(extract(epoch FROM started_at - created_at))::numeric * 1000, 1) || ' max ' || round(max(extract(epoch FROM started_at - created_at))::numeric * 1000, 1) FROM jobs"
kill $api $w; wait $api $w 2>/dev/null || true
RUST_LOG=info "$bin" serve --addr 127.0.0.1:18182 --workers 1 --database-url "sqlite://$tmp/t.db" 2>"$tmp/s.log" & s=$!
sleep 1
run 127.0.0.1:18182
kill $s; wait $s 2>/dev/null || true
python3 - "$tmp/t.db" <<'PY'
import sqlite3, sys, datetime as d
rows = sqlite3.connect(sys.argv[1]).execute("select created_at, started_at from jobs").fetchall()
p = lambda s: d.datetime.fromisoformat(s.replace("Z", "+00:00"))
ms = [(p(b) - p(a)).total_seconds() * 1000 for a, b in rows]
print(f"sqlite, in-process worker: submit->running ms avg {sum(ms)/len(ms):.1f} max {max(ms):.1f}")
PY
rm -rf "$tmp"
