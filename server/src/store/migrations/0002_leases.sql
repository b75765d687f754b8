-- mlemp schema version 2: the shared queue. A worker claims a job by setting lease_owner and
-- lease_until (ms since the epoch, PostgreSQL's clock) and renews the lease by heartbeat; a job
-- whose lease expired is claimable again. attempts counts claims, completions counts stored
-- final results (1 for every finished job: the test of "no job run to completion twice").
ALTER TABLE jobs
    ADD COLUMN lease_owner      text,
    ADD COLUMN lease_until      bigint,
    ADD COLUMN attempts         integer NOT NULL DEFAULT 0,
    ADD COLUMN completions      integer NOT NULL DEFAULT 0,
    ADD COLUMN cancel_requested boolean NOT NULL DEFAULT false;
CREATE INDEX jobs_claimable ON jobs (id) WHERE status IN ('queued', 'running');
