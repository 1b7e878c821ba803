"""Every row of a settle matrix beside the same row of an earlier one: verdict, p95 and peak strain, re-drape drift.

    python compare.py NOW.jsonl EARLIER.jsonl     (a markdown table; rows of EARLIER not in NOW are left out)
"""
import json
import sys
from pathlib import Path


def rows(path: str) -> dict:
    return {(r["template"], r["body"]): r for r in map(json.loads, Path(path).read_text().splitlines()) if r}


def cells(r: dict) -> str:
    c = r["checks"]
    return f"{r['verdict']}, {c['strain_p95'] * 100:.2f} %, {c['peak_strain'] * 100:.2f} %, {c['drift_mean'] * 1000:.2f}"


now, earlier = rows(sys.argv[1]), rows(sys.argv[2])
print("| template | body | verdict | p95 | peak | re-drape [mm] | earlier: verdict, p95, peak, re-drape |")
print("|---|---|---|---:|---:|---:|---|")
for key, r in now.items():
    c = r["checks"]
    before = cells(earlier[key]) if key in earlier else ""
    print(f"| {key[0]} | {key[1]} | {r['verdict']} | {c['strain_p95'] * 100:.2f} % | {c['peak_strain'] * 100:.2f} % | {c['drift_mean'] * 1000:.2f} | {before} |")
print()
print(f"{sum(r['verdict'] == 'READY' for r in now.values())}/{len(now)} READY (the same rows earlier: "
      f"{sum(earlier[k]['verdict'] == 'READY' for k in now if k in earlier)}); re-drape under 2 mm on "
      f"{sum(r['checks']['drift_mean'] < 0.002 for r in now.values())}/{len(now)} "
      f"({sum(earlier[k]['checks']['drift_mean'] < 0.002 for k in now if k in earlier)})")
