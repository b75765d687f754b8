#!/usr/bin/env bash
# Side-by-side speed of two client binaries on the same runs, interleaved (old, new, old, new,
# ...), single-threaded; prints cpu_s (process CPU seconds, result.json) of each run and the medians.
# Usage: notes/restructure-speed.sh OLD_CLIENT NEW_CLIENT [REPS]
set -u
OLD=$1; NEW=$2; REPS=${3:-3}
cases=(
  "cavity32 cases/cavity.json --set stop.t_end=10"
  "cavity64 cases/cavity.json --set grid.nx=64 --set grid.ny=64 --set stop.t_end=1 --set output.average_over=0.5"
  "divfree32 cases/cavity.json --set schemes.transfer=flip --set schemes.flip=0.95 --set schemes.g2p=divfree --set stop.t_end=4"
)
for c in "${cases[@]}"; do
  set -- $c; name=$1; shift
  for r in $(seq "$REPS"); do
    for which in old new; do
      bin=$OLD; [ $which = new ] && bin=$NEW
      $bin run "$@" --threads 1 --quiet --out /tmp/speed-$which >/dev/null 2>&1
      python3 -c "import json;print('$name', '$which', json.load(open('/tmp/speed-$which/result.json'))['cpu_s'])"
    done
  done
done | tee /tmp/speed.txt
python3 - <<'PY'
import statistics as st, collections
d = collections.defaultdict(list)
for l in open('/tmp/speed.txt'):
    n, w, t = l.split(); d[(n, w)].append(float(t))
for n in dict.fromkeys(k[0] for k in d):
    o, w = st.median(d[(n, 'old')]), st.median(d[(n, 'new')])
    print(f"{n}: old median {o:.3f} s, new median {w:.3f} s, new/old {w / o:.3f}")
PY
