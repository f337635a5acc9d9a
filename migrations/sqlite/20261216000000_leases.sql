-- Leases instead of start-up recovery: a claim holds a job until
-- `lease_until` (the database clock, '%Y-%m-%dT%H:%M:%fZ'), extended by the
-- worker's heartbeat; an expired lease lets another worker claim it.
-- `revision` counts the changes a watcher can see (status, progress): the
-- ids of the job's event stream.
ALTER TABLE jobs RENAME COLUMN heartbeat_at TO lease_until;
UPDATE jobs SET lease_until = NULL;
ALTER TABLE jobs ADD COLUMN revision INTEGER NOT NULL DEFAULT 0;

-- Claims scan only unfinished jobs, in submission order.
CREATE INDEX jobs_unfinished ON jobs (seq) WHERE status IN ('queued', 'running');
-- Retention deletes by age of finished jobs.
CREATE INDEX jobs_by_finish ON jobs (finished_at) WHERE finished_at IS NOT NULL;
