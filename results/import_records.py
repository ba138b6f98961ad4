#!/usr/bin/env python3
"""Turns Fetch run directories into `dcil sweep` records, so that

    dcil sweep --env fetch --demos 3,4,6 --seeds 1 --resume --out results/fetch-sweep

reuses them (it prints the table and draws fig7_fetch) instead of training again.

Two kinds of run directory, named demo-D-seed-S:
- `dcil train --env fetch --demo-seed D --seed S --out DIR` (config.toml, summary.json,
  metrics.csv): the records are the sweep's own, settings and summary as written;
- `fetch_dcil` (summary.json, metrics.csv; its settings are SETTINGS_TOML, `dcil config --env
  fetch` of the code that ran it): `fetch_dcil` and `dcil train --env fetch` give the same blob
  bit for bit for the same settings (docs/results.md). The one field `fetch_dcil` did not
  write, `policy_from_step`, is derived by the trainer's rule (the first full chain, else the
  latest evaluation that chained the most skills when the final policy is that one, else the
  end).

usage: import_records.py RUNS_DIR SETTINGS_TOML OUT_DIR
"""
import csv, json, pathlib, re, sys

runs_dir, settings_file, out_dir = map(pathlib.Path, sys.argv[1:4])
text = settings_file.read_text() if settings_file.is_file() else ""
base = text.split("\n", 1)[1] if "\n" in text else ""  # without the comment line
out_dir.mkdir(parents=True, exist_ok=True)
records = []
for d in sorted(runs_dir.glob("demo-*-seed-*")):
    summary = d / "summary.json"
    if not summary.exists():
        continue
    demo, seed = map(int, re.match(r"demo-(\d+)-seed-(\d+)", d.name).groups())
    s = json.loads(summary.read_text())
    rows = list(csv.DictReader(open(d / "metrics.csv")))
    evals = [[int(r["env_steps"]), r["chain_success"] in ("true", "1"), 0] for r in rows]
    if (d / "config.toml").exists():
        s["out"] = None
        records.append({"demo": demo, "settings": (d / "config.toml").read_text(),
                        "summary": s, "evals": evals})
        continue
    settings = re.sub(r"(?m)^seed = \d+$", f"seed = {seed}", base, count=1)
    settings = re.sub(r"(?m)^demo_seed = \d+$", f"demo_seed = {demo}", settings, count=1)
    if s["chain_success"]:
        from_step = s["env_steps"]
    else:
        best = max(rows, key=lambda r: (int(r["skills_reached"]), int(r["env_steps"])), default=None)
        from_step = (int(best["env_steps"]) if best and int(best["skills_reached"]) > 0
                     and int(best["skills_reached"]) == s["skills_reached"] else s["env_steps"])
    records.append({
        "demo": demo,
        "settings": settings,
        "summary": {
            "chain_success": s["chain_success"], "chain_strict": s["chain_strict"],
            "env_steps": s["env_steps"],
            "env_steps_to_first_chain": s["env_steps_to_first_chain"],
            "wall_seconds_to_first_chain": s["wall_seconds_to_first_chain"],
            "wall_seconds": s["wall_seconds"],
            "env_steps_per_second": s["env_steps_per_second"],
            "skills_reached": s["skills_reached"], "skills_total": s["skills_total"],
            "max_zone": 0, "box_placed": s["box_placed"], "policy_from_step": from_step,
            "seed": seed, "demo": f"expert:{demo}", "variant": "full",
            "divergences": s["divergences"], "diverged": s["diverged"], "out": None,
        },
        "evals": evals,
    })
(out_dir / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
print(f"{len(records)} records into {out_dir / 'runs.jsonl'}")
