#!/usr/bin/env bash
# Issue 5: PPO steps/s on the real MJX env, the model env (a random-weight
# GRU-256 stand-in) and the zero-cost ceiling. Robots one after another, not
# side by side: these are timings, and each ratio comes from one process.
#   ROBOTS="hopper ant humanoid" NUM_ENVS=4096 bash benchmarks/gpu/ppo_speed.sh
# REAL_STEPS gives the real env its own budget (the cheap envs' ratio wants
# a long timed stretch: STEPS=50000000 REAL_STEPS=6000000). ENVS picks the
# envs (ppo_speed.py's --envs; ENVS=model,model_flax,zero: the fused GRU
# against flax's beside the ceiling, no MJX; ENVS=model,model_nonet,zero:
# the model env without its network, to split its cost).
source "$(dirname "$0")/common.sh"
ROBOTS=${ROBOTS:-hopper ant humanoid}
NUM_ENVS=${NUM_ENVS:-4096}
STEPS=${STEPS:-6000000}
X=(--num-envs $NUM_ENVS --steps $STEPS ${REAL_STEPS:+--real-steps $REAL_STEPS} ${ENVS:+--envs $ENVS}); [ "${TINY:-0}" = 1 ] && X=(--tiny ${ENVS:+--envs $ENVS})
# Files named by robot and envs: a second configuration on a warm machine
# (whose $O persists) must not overwrite the first (session 22's hopper).
for r in $ROBOTS; do
  f=$O/ppo_speed_${r}_${NUM_ENVS//,/-}${ENVS:+_${ENVS//,/-}}
  timeout $(left) python3 $R/benchmarks/ppo_speed.py --robot $r "${X[@]}" \
    --out $f.json > $f.log 2>&1
  echo "[$r] rc $? at $(elapsed) s"
done
python3 - "$O" <<'PY' | tee $O/table.md
import glob, json, os, sys
print('| robot | envs | real steps/s | model steps/s | model (flax GRU) steps/s | model (no net) steps/s | zero steps/s | model/zero | flax/zero | no net/zero | model/real | compile s real/model/flax/no net/zero |')
print('|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|')
for f in sorted(glob.glob(os.path.join(sys.argv[1], 'ppo_speed_*.json'))):
  res = json.load(open(f))
  for row in res.get('rows', []):
    g = lambda e, k: row[e][k] if e in row else float('nan')
    r = lambda k: row.get(k, float('nan'))
    print(f"| {res['robot']} | {row['num_envs']:,} | {g('real', 'sps_train'):,.0f} | "
          f"{g('model', 'sps_train'):,.0f} | {g('model_flax', 'sps_train'):,.0f} | "
          f"{g('model_nonet', 'sps_train'):,.0f} | "
          f"{g('zero', 'sps_train'):,.0f} | {r('model_over_zero'):.3f} | "
          f"{r('model_flax_over_zero'):.3f} | {r('model_nonet_over_zero'):.3f} | "
          f"{r('model_over_real'):.2f} | "
          f"{g('real', 'compile_s'):.0f}/{g('model', 'compile_s'):.0f}/"
          f"{g('model_flax', 'compile_s'):.0f}/{g('model_nonet', 'compile_s'):.0f}/"
          f"{g('zero', 'compile_s'):.0f} |")
PY
finish
