#!/usr/bin/env bash
# Claims per second with 8 concurrent no-op workers (pgbench clients) running
# the store's PostgreSQL claim statement and a fenced finish (claim.sql), on
# 200,000 queued jobs. Usage: TBIS_TEST_POSTGRES_URL=... .ci/measure/claims.sh
set -euo pipefail
cd "$(dirname "$0")"
pg=${TBIS_TEST_POSTGRES_URL:?}
url="${pg%/*}/claims"
psql -q "$pg" -c 'DROP DATABASE IF EXISTS claims' -c 'CREATE DATABASE claims' 2>/dev/null
psql -q "$url" -f ../../migrations/postgres/20261216000000_jobs.sql
psql -q "$url" -c "INSERT INTO jobs (id, spec, created_at) SELECT gen_random_uuid(), '{}', now() FROM generate_series(1, 200000)" -c 'VACUUM ANALYZE jobs'
pgbench -n -c 8 -j 2 -T 10 -f claim.sql "$url" 2>&1 | grep -E 'processed|latency average|tps'
