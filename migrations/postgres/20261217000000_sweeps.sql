-- Sweeps: a job whose spec has `sweep` is split into runs (every train at
-- every speed, then one static crawl per train). Runs are grouped into
-- tasks that any worker claims under a lease of its own; each finished run
-- is stored at once, so a lost task loses only the runs in flight. Once
-- every task is done the job itself becomes claimable: its worker builds
-- the report and reruns the governing run with full outputs.
ALTER TABLE jobs ADD COLUMN runs INTEGER;                    -- NULL: a single run
ALTER TABLE jobs ADD COLUMN runs_done INTEGER NOT NULL DEFAULT 0;

CREATE TABLE sweep_tasks (
    job_id      UUID    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    task        INTEGER NOT NULL,                        -- position in the plan
    first_run   INTEGER NOT NULL,                        -- runs first_run .. end_run - 1
    end_run     INTEGER NOT NULL,
    status      TEXT    NOT NULL DEFAULT 'queued' CHECK (status IN ('queued', 'running', 'done')),
    lease_until TIMESTAMPTZ,
    attempts    INTEGER NOT NULL DEFAULT 0,
    PRIMARY KEY (job_id, task)
);
CREATE INDEX sweep_tasks_open ON sweep_tasks (job_id, task) WHERE status <> 'done';

-- One finished run: its peaks (JSON), written once.
CREATE TABLE sweep_rows (
    job_id UUID    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    run    INTEGER NOT NULL,
    row    TEXT    NOT NULL,
    PRIMARY KEY (job_id, run)
);

-- The body of GET /v1/jobs/{id}/sweep, stored with the results.
ALTER TABLE results ADD COLUMN sweep TEXT;
