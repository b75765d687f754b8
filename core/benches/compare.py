#!/usr/bin/env python3
"""Side-by-side timing of two builds of a bench binary on the same machine in one run.

Usage: core/benches/compare.py BEFORE_BIN AFTER_BIN [ROUNDS]

Runs BEFORE and AFTER alternately ROUNDS times each (default 5; ABAB... so machine load hits
both alike), parses every "name: T us/call   checksum C" line they print (the format of
core/benches/interp.rs) and prints, per line, the median over the rounds of each build, the
ratio before / after and whether the checksums agree to 12 significant digits. Build the two
binaries with `cargo bench -p mlemp-core --bench interp --no-run` at the two commits and copy
them out of target/release/deps/ first.
"""
import re
import statistics
import subprocess
import sys

LINE = re.compile(r"^\s*(.+?):\s+([0-9.]+) us/call\s+checksum (\S+)$")


def run(binary):
    out = subprocess.run([binary], check=True, capture_output=True, text=True).stdout
    rows = {}
    for line in out.splitlines():
        m = LINE.match(line)
        if m:
            rows[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    return rows


def main():
    before, after = sys.argv[1], sys.argv[2]
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    times = {"before": {}, "after": {}}
    sums = {"before": {}, "after": {}}
    for _ in range(rounds):
        for label, binary in (("before", before), ("after", after)):
            for name, (us, chk) in run(binary).items():
                times[label].setdefault(name, []).append(us)
                sums[label][name] = chk
    print(f"median of {rounds} alternating runs per build, us/call (each run: median of 15 batches)")
    print(f"{'stencil build':>44}  {'before':>10}  {'after':>10}  {'before/after':>12}  checksums")
    for name, tb in times["before"].items():
        ta = times["after"].get(name)
        if not ta:
            continue
        mb, ma = statistics.median(tb), statistics.median(ta)
        cb, ca = sums["before"][name], sums["after"][name]
        same = "equal" if abs(cb - ca) <= 1e-12 * max(abs(cb), abs(ca), 1e-300) else f"{cb:.15e} vs {ca:.15e}"
        print(f"{name:>44}  {mb:10.3f}  {ma:10.3f}  {mb / ma:12.2f}  {same}")


if __name__ == "__main__":
    main()
