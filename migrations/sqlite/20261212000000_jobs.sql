-- Jobs, their results and their series. Every state change of a job is one
-- UPDATE (or one transaction); results are written once, when a job succeeds.

CREATE TABLE jobs (
    -- Insertion order: ties of created_at are broken by it; cursors encode it.
    seq              INTEGER PRIMARY KEY AUTOINCREMENT,
    id               TEXT    NOT NULL UNIQUE,          -- UUID, hyphenated
    name             TEXT,                             -- spec.name, for lists
    status           TEXT    NOT NULL DEFAULT 'queued'
                     CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    progress         REAL    NOT NULL DEFAULT 0 CHECK (progress >= 0 AND progress <= 1),
    spec             TEXT    NOT NULL,                 -- the normalised spec (JSON)
    created_at       TEXT    NOT NULL,                 -- RFC 3339, UTC, fixed width
    started_at       TEXT,
    finished_at      TEXT,
    heartbeat_at     TEXT,                             -- last progress write of the running attempt
    attempts         INTEGER NOT NULL DEFAULT 0,       -- claims so far
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    error_title      TEXT,
    error_detail     TEXT
);

CREATE INDEX jobs_by_status ON jobs (status, created_at, seq);

-- The bodies of GET .../results and .../envelopes, stored once.
CREATE TABLE results (
    job_id    TEXT NOT NULL PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    results   TEXT NOT NULL,
    envelopes TEXT NOT NULL
);

-- One time history; `t` is a BLOB of little-endian f64.
CREATE TABLE series (
    job_id   TEXT    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name     TEXT    NOT NULL,
    unit     TEXT    NOT NULL,
    position INTEGER NOT NULL,
    t        BLOB    NOT NULL,
    PRIMARY KEY (job_id, name)
);

-- One column of a series; `samples` is a BLOB of little-endian f64.
CREATE TABLE series_columns (
    job_id   TEXT    NOT NULL,
    name     TEXT    NOT NULL,
    position INTEGER NOT NULL,
    label    TEXT    NOT NULL,
    probe    TEXT,                                     -- JSON {span, x, y} or NULL
    samples  BLOB    NOT NULL,
    PRIMARY KEY (job_id, name, position),
    FOREIGN KEY (job_id, name) REFERENCES series (job_id, name) ON DELETE CASCADE
);
