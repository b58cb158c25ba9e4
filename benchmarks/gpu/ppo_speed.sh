#!/usr/bin/env bash
# Issue 5: PPO steps/s on the real MJX env, the model env (a random-weight
# GRU-256 stand-in) and the zero-cost ceiling. Robots one after another, not
# side by side: these are timings, and each ratio comes from one process.
#   ROBOTS="hopper ant humanoid" NUM_ENVS=4096 bash benchmarks/gpu/ppo_speed.sh
# REAL_STEPS gives the real env its own budget (the cheap envs' ratio wants
# a long timed stretch: STEPS=50000000 REAL_STEPS=6000000). ENVS picks the
# envs (ppo_speed.py's --envs; ENVS=model,model_flax,zero: the fused GRU
# against flax's beside the ceiling, no MJX; ENVS=model,model_nonet,zero:
# the model env without its network, to split its cost;
# ENVS=model,model_gemm,zero: the action's projection elementwise (the
# default) against a GEMM; ENVS=model,model_pallas,zero: the GRU step as one
# Pallas kernel). EXTRA: more ppo_speed.py flags for every robot, TAG a name
# for them in the files' names (the issue's own PPO settings at 4,096 envs:
# EXTRA="--rounds 16 --ppo num_minibatches=32 --ppo unroll_length=5" TAG=issue;
# the ratio's spread within a process: EXTRA="--repeats 3").
source "$(dirname "$0")/common.sh"
ROBOTS=${ROBOTS:-hopper ant humanoid}
NUM_ENVS=${NUM_ENVS:-4096}
STEPS=${STEPS:-6000000}
X=(--num-envs $NUM_ENVS --steps $STEPS ${REAL_STEPS:+--real-steps $REAL_STEPS} ${ENVS:+--envs $ENVS}); [ "${TINY:-0}" = 1 ] && X=(--tiny ${ENVS:+--envs $ENVS})
X+=(${EXTRA:-})
# Files named by robot and envs: a second configuration on a warm machine
# (whose $O persists) must not overwrite the first (session 22's hopper).
for r in $ROBOTS; do
  f=$O/ppo_speed_${r}_${NUM_ENVS//,/-}${ENVS:+_${ENVS//,/-}}${TAG:+_$TAG}
  timeout $(left) python3 $R/benchmarks/ppo_speed.py --robot $r "${X[@]}" \
    --out $f.json > $f.log 2>&1
  echo "[$r] rc $? at $(elapsed) s"
done
python3 - "$O" "$R" <<'PY' | tee $O/table.md
import glob, json, os, sys
# One line per env of each run: its training steps/s and its ratio to the
# zero-cost ceiling (and to MJX) of the same process.
sys.path.insert(0, os.path.join(sys.argv[2], 'benchmarks'))
from ppo_speed import ENV_NAMES as ENVS
print('| robot | envs | PPO (batch x minibatches, unroll) | env | steps/s | / zero | / real | compile s |')
print('|---|---:|---|---|---:|---:|---:|---:|')
for f in sorted(glob.glob(os.path.join(sys.argv[1], 'ppo_speed_*.json'))):
  res = json.load(open(f))
  for row in res.get('rows', []):
    c = row['ppo_config']
    ppo = f"{c['batch_size']} x {c['num_minibatches']}, {c['unroll_length']}"
    reps = row.get('repeats', [row])  # --repeats: one line per run
    for i, runs in enumerate(reps):
      for e in ENVS:
        if e not in runs:
          continue
        ratio = lambda b: (f"{runs[e]['sps_train'] / runs[b]['sps_train']:.3f}"
                           if b in runs and b != e else '')
        print(f"| {res['robot']} | {row['num_envs']:,} | {ppo} | {e}"
              f"{f' ({i + 1})' if len(reps) > 1 else ''} | "
              f"{runs[e]['sps_train']:,.0f} | {ratio('zero')} | "
              f"{ratio('real')} | {runs[e]['compile_s']:.0f} |")
    for k in row:
      if k.endswith('_each'):
        print(f"| {res['robot']} | {row['num_envs']:,} | {ppo} | "
              f"{k[:-5]}, mean of {len(row[k])} | | {row[k[:-5]]:.3f} | | |")
PY
finish
