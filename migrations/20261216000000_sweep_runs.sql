-- The runs of a sweep job (docs/design-check-api.md): one row per train and
-- speed, claimed one at a time by any worker, its peaks stored as it finishes.

CREATE TABLE sweep_runs (
    job_id    TEXT    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    run_index INTEGER NOT NULL,                        -- Spec::sweep_runs order
    status    TEXT    NOT NULL DEFAULT 'queued'
              CHECK (status IN ('queued', 'running', 'done', 'cancelled')),
    attempts  INTEGER NOT NULL DEFAULT 0,              -- claims so far
    row       TEXT,                                    -- the run's peaks (JSON), once done
    PRIMARY KEY (job_id, run_index)
);

CREATE INDEX sweep_runs_by_status ON sweep_runs (status, job_id, run_index);
