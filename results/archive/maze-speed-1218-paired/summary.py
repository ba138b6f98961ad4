"""Medians of a paired grid (runs.txt from run.sh here or in maze-speed-1218-deficit): per build or setting, and run by run."""
import statistics as st
import sys

rows = [l.split() for l in open(sys.argv[1] if len(sys.argv) > 1 else "runs.txt")]
by = {}
for b, d, s, steps, wall, strict in rows:
    by.setdefault(b, {})[(d, s)] = (int(steps), float(wall), strict == "True")
a, b = list(by)
keys = [k for k in by[a] if k in by[b]]
for name in (a, b):
    w = [by[name][k][1] for k in keys]
    steps = sum(by[name][k][0] for k in keys)
    print(f"{name}: {len(w)} runs, {sum(by[name][k][2] for k in keys)} strict chains, "
          f"median {st.median(w):.1f} s, median env steps {st.median([by[name][k][0] for k in keys]):.0f}, slowest {max(w):.1f} s, fastest {min(w):.1f} s, "
          f"{steps / sum(w):.0f} env steps/s over all runs")
same = all(by[a][k][0] == by[b][k][0] for k in keys)
r = [by[b][k][1] / by[a][k][1] for k in keys]
print(f"env steps to the first chain equal run by run: {same}; "
      f"{b}/{a} per run: median {st.median(r):.2f} ({min(r):.2f}-{max(r):.2f}), "
      f"faster in {sum(x < 1 for x in r)} of {len(r)}")
