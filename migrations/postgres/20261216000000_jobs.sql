-- Jobs, their results and their series: the layout of the SQLite store
-- (migrations/sqlite), in PostgreSQL types. Samples are BYTEA of
-- little-endian f64, byte for byte the SQLite BLOBs.

CREATE TABLE jobs (
    -- Insertion order: claims and list cursors follow it.
    seq              BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    id               UUID        NOT NULL UNIQUE,
    name             TEXT,
    status           TEXT        NOT NULL DEFAULT 'queued'
                     CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    progress         DOUBLE PRECISION NOT NULL DEFAULT 0 CHECK (progress >= 0 AND progress <= 1),
    spec             TEXT        NOT NULL,             -- the normalised spec (JSON)
    created_at       TIMESTAMPTZ NOT NULL,
    started_at       TIMESTAMPTZ,
    finished_at      TIMESTAMPTZ,
    lease_until      TIMESTAMPTZ,                      -- the running attempt's claim, database clock
    attempts         INTEGER     NOT NULL DEFAULT 0,   -- claims so far
    cancel_requested BOOLEAN     NOT NULL DEFAULT false,
    error_title      TEXT,
    error_detail     TEXT,
    revision         BIGINT      NOT NULL DEFAULT 0    -- changes a watcher sees: event ids
);

CREATE INDEX jobs_by_status ON jobs (status, seq);
CREATE INDEX jobs_unfinished ON jobs (seq) WHERE status IN ('queued', 'running');
CREATE INDEX jobs_by_finish ON jobs (finished_at) WHERE finished_at IS NOT NULL;

CREATE TABLE results (
    job_id    UUID NOT NULL PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    results   TEXT NOT NULL,
    envelopes TEXT NOT NULL
);

CREATE TABLE series (
    job_id   UUID    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name     TEXT    NOT NULL,
    unit     TEXT    NOT NULL,
    position INTEGER NOT NULL,
    t        BYTEA   NOT NULL,
    PRIMARY KEY (job_id, name)
);

CREATE TABLE series_columns (
    job_id   UUID    NOT NULL,
    name     TEXT    NOT NULL,
    position INTEGER NOT NULL,
    label    TEXT    NOT NULL,
    probe    TEXT,
    samples  BYTEA   NOT NULL,
    PRIMARY KEY (job_id, name, position),
    FOREIGN KEY (job_id, name) REFERENCES series (job_id, name) ON DELETE CASCADE
);

-- Wakes idle workers (LISTEN tbis_queue) when a job becomes claimable;
-- they poll as well, so a lost notification only delays a claim.
CREATE FUNCTION tbis_notify_queue() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    PERFORM pg_notify('tbis_queue', '');
    RETURN NULL;
END;
$$;

CREATE TRIGGER jobs_notify_queue
    AFTER INSERT OR UPDATE OF status ON jobs
    FOR EACH ROW WHEN (NEW.status = 'queued')
    EXECUTE FUNCTION tbis_notify_queue();
