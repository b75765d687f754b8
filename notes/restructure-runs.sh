#!/usr/bin/env bash
# Runs the restructure reference set and prints every result.json metric and the last
# diagnostics record (timings ms_* / wall_s / cpu_s dropped), one "case key value" per line,
# numbers printed with repr() (shortest round-trip: equal text <=> equal bits).
# Usage: notes/restructure-runs.sh OUTDIR > notes/restructure-<when>.txt
set -u
OUT=${1:-/tmp/restructure}
C=target/debug/mlemp-client
SHORT="--set stop.t_end=2 --set output.average_over=0.5"
FLIP="--set schemes.transfer=flip --set schemes.flip=0.95 $SHORT"
run() { name=$1; shift; $C run "$@" --quiet --threads 2 --out "$OUT/$name" >/dev/null 2>&1; echo "$name rc $?"; }
run cavity cases/cavity.json
run cavity-re100 cases/cavity-re100.json --set stop.t_end=3
run flip-divfree cases/cavity.json $FLIP --set schemes.g2p=divfree
run g2p-rbf_mq cases/cavity.json $FLIP --set schemes.g2p=rbf_mq
run g2p-rbf_bubble cases/cavity.json $FLIP --set schemes.g2p=rbf_bubble
run g2p-aniso_bubble cases/cavity.json $FLIP --set schemes.g2p=aniso_bubble
run g2p-bicubic cases/cavity.json $FLIP --set schemes.g2p=bicubic
run g2p-mac_linear cases/cavity.json $FLIP --set schemes.g2p=mac_linear
run p2g-rbf_mq cases/cavity.json $FLIP --set schemes.p2g=rbf_mq
run viscous-grid cases/cavity.json --set schemes.viscous=grid $SHORT
run viscous-mps cases/cavity.json $FLIP --set schemes.viscous=mps --set schemes.pressure_split=end
run channel-re100 cases/channel-re100.json --set stop.t_end=1 --set output.average_over=0.5
run step-re100 cases/step-re100.json --set stop.t_end=1 --set output.average_over=0.5
python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
skip = lambda k: k.startswith("ms_") or k in ("wall_s", "cpu_s")
for name in sorted(os.listdir(out)):
    p = os.path.join(out, name, "result.json")
    if not os.path.exists(p):
        print(name, "NO_RESULT"); continue
    r = json.load(open(p))
    for k in ("status", "reason", "stopped_by", "steps", "t", "message"):
        print(name, k, repr(r.get(k)))
    for k, v in sorted(r.get("metrics", {}).items()):
        print(name, "metrics." + k, repr(v))
    for k, v in sorted((r.get("last") or {}).items()):
        if not skip(k):
            print(name, "last." + k, repr(v))
    for pn, pv in sorted(r.get("probes", {}).items()):
        print(name, "probe." + pn, repr(pv))
    d = os.path.join(out, name, "diagnostics.csv")
    if os.path.exists(d):
        lines = open(d).read().strip().split("\n")
        hdr = lines[0].split(","); last = lines[-1].split(",")
        for k, v in zip(hdr, last):
            if not skip(k):
                print(name, "csv." + k, v)
PY
