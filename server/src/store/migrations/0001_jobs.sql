-- mlemp schema version 1: jobs with their scenes, checkpoints, diagnostics record batches and
-- the run-directory files of finished jobs. Everything a job owns goes with it (ON DELETE CASCADE).
CREATE TABLE jobs (
    id              text PRIMARY KEY,          -- time-ordered: ORDER BY id is creation order
    status          text NOT NULL,             -- queued | running | succeeded | failed | cancelled
    record          text NOT NULL,             -- the job record as JSON (crate::record::JobRecord)
    scene           bytea NOT NULL,            -- MessagePack of mlemp_core::Scene
    idempotency_key text UNIQUE,
    body_hash       bigint                     -- FNV-1a 64 of the request body (bits as i64)
);
CREATE TABLE checkpoints (
    job_id text PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    data   bytea NOT NULL                      -- MessagePack of the core's checkpoint
);
CREATE TABLE record_batches (
    job_id text NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    first  bigint NOT NULL,                    -- index of the batch's first record in the run
    data   bytea NOT NULL,
    PRIMARY KEY (job_id, first)
);
CREATE TABLE files (
    job_id text NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name   text NOT NULL,
    data   bytea NOT NULL,
    PRIMARY KEY (job_id, name)
);
