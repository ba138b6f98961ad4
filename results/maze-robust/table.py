"""Issue 32's tables from results/maze-robust/*.csv: per set and noise level, the strict
chains of 100 (pushes: runs that reached the last goal with recovery), before and after, f32 and
int8, as the mean over the set's policies, the worst one, and how many reach 95 (f32) or 90
(int8) of 100; then env steps and wall time to the exported policy. A second argument names the
two configurations compared (default `before,after`; `after,dcil2`: DCIL beside DCIL-II)."""
import csv
import statistics as st
import sys
from pathlib import Path

here = Path(sys.argv[1])
A, B = (sys.argv[2] if len(sys.argv) > 2 else "before,after").split(",")


def load(config, set_):
    p = here / f"{config}-{set_}.csv"
    if not p.exists():
        return None
    with p.open() as f:
        return list(csv.DictReader(f))


# The default pair shows every set either has; a pair named shows the sets both have.
both = len(sys.argv) > 2
sets = [
    s
    for s in ("grid", "test", "fresh", "dev")
    if (load(A, s) and load(B, s)) or (not both and (load(A, s) or load(B, s)))
]
for set_ in sets:
    before, after = load(A, set_), load(B, set_)
    rows = before or after
    levels = [k[4:] for k in rows[0] if k.startswith("f32 ")]
    n = {c: len(r) for c, r in ((A, before), (B, after)) if r}
    print(f"\n### {set_} ({', '.join(f'{c}: {k} runs' for c, k in n.items())})\n")
    print(f"| noise | f32 {A} | f32 {B} | int8 {A} | int8 {B} |")
    print("|---|---|---|---|---|")

    def cell(rs, key, bar):
        if not rs:
            return "–"
        v = [int(r[key]) for r in rs]
        return f"{st.mean(v):.1f} (worst {min(v)}, {sum(x >= bar for x in v)} of {len(v)} ≥ {bar})"

    for lv in levels:
        print(
            f"| {lv} | {cell(before, 'f32 ' + lv, 95)} | {cell(after, 'f32 ' + lv, 95)} "
            f"| {cell(before, 'int8 ' + lv, 90)} | {cell(after, 'int8 ' + lv, 90)} |"
        )
    def worse(rs, k):
        if not rs:
            return "–"
        fwd, rec = f"{k} push{'es' if k > 1 else ''} ≤ 0.4 ±1 rad forward only", f"{k} push{'es' if k > 1 else ''} ≤ 0.4 ±1 rad recovery"
        n = sum(int(r["f32 " + rec]) < int(r["f32 " + fwd]) for r in rs)
        return f"{n} of {len(rs)}"

    print(f"\n| | {A} | {B} |\n|---|---|---|")
    for k in (1, 2):
        print(f"| f32 policies that recovery brings fewer runs to the end than forward only, {k} push(es) | {worse(before, k)} | {worse(after, k)} |")
    def kept(rs):
        if not rs:
            return "–"
        return f"{sum(int(r['int8 exact']) == 100 for r in rs)} of {len(rs)}"

    print(f"| int8 forms that keep the exact chain | {kept(before)} | {kept(after)} |")

    def steps(rs, key):
        if not rs:
            return "–"
        v = [float(r[key]) for r in rs if r[key]]
        return f"median {st.median(v):,.0f}, max {max(v):,.0f} ({len(v)} of {len(rs)})"

    print(f"| env steps to the first chain | {steps(before, 'first_chain')} | {steps(after, 'first_chain')} |")
    print(f"| env steps to the exported policy | {steps(before, 'policy_from_step')} | {steps(after, 'policy_from_step')} |")
    print(f"| wall seconds to the exported policy | {steps(before, 'wall_to_policy')} | {steps(after, 'wall_to_policy')} |")
