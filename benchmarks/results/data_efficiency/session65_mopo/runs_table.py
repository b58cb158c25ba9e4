"""Per-run table of a folder's MOPO-style runs (this one's: hopper and ant,
1,000 and 10,000 tuples; session66_mopo's: walker2d and humanoid, 1,000,
10,000 and 100,000), with the factors summarize.py computed in its
summary.json.

    python benchmarks/results/data_efficiency/session65_mopo/runs_table.py [FOLDER]
"""
import glob
import json
import os
import sys

HERE = (sys.argv[1] if len(sys.argv) > 1
        else os.path.dirname(os.path.abspath(__file__)))
ROBOTS = ("hopper", "halfcheetah", "walker2d", "ant", "humanoid")  # the paper's order
rows = {(r["robot"], r["tuples"], r["seed"]): r
        for r in json.load(open(os.path.join(HERE, "summary.json")))["rows"]
        if r["variant"] and r["velocity_frame"] == "world"}
print("| robot | tuples | seed | MJX return | model predicted | distance (m) "
      "| episode length (of the eval's) | baseline steps to its return | factor |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for f in sorted(glob.glob(os.path.join(HERE, "model_*.json")),
                key=lambda f: (ROBOTS.index(json.load(open(f))["robot"]),
                               json.load(open(f))["tuples"],
                               json.load(open(f))["seed"])):
    d = json.load(open(f))
    s = rows[(d["robot"], d["tuples"], d["seed"])]
    p = d["eval"]["policy"]
    print(f"| {d['robot']} | {d['tuples']:,} | {d['seed']} | {d['mjx_return']:.1f} "
          f"| {d['model_predicted_return']:.1f} | {p['distance_mean']:.2f} "
          f"| {p['length_mean']:.0f} of {d['eval']['episode_length']} | {s['baseline_steps']:,.0f} | {s['factor']:.3f} |")
