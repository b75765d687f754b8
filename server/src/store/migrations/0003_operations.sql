-- mlemp schema version 3: numbers for /metrics. mlemp_counters holds cluster-wide counters
-- (lease_expiries: claims of a job whose lease had expired, i.e. whose worker stopped
-- heartbeating); mlemp_nodes holds each node's solver step counter since it started, written by
-- its heartbeat (seen_ms: PostgreSQL's clock at that write, ms since the epoch).
CREATE TABLE mlemp_counters (
    name  text PRIMARY KEY,
    value bigint NOT NULL
);
INSERT INTO mlemp_counters (name, value) VALUES ('lease_expiries', 0);
CREATE TABLE mlemp_nodes (
    node    text PRIMARY KEY,
    steps   bigint NOT NULL,
    seen_ms bigint NOT NULL
);
