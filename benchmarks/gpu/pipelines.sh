#!/usr/bin/env bash
# Issue 4: zsl run (collect, fit, PPO per task in the model, MJX check) for
# the robots named in ROBOTS, side by side on one GPU.
#   ROBOTS="hopper ant" OUT=... bash benchmarks/gpu/pipelines.sh   (TINY=1: CPU)
# VARIANTS="NAME:FLAGS ..." runs each robot once per variant, FLAGS joined by
# "+" (e.g. "base cpufit:--fit-hidden=128+--fit-epochs=30"); a variant's run
# folder is ROBOT_NAME ("base": no flags, folder ROBOT).
source "$(dirname "$0")/common.sh"
ROBOTS=${ROBOTS:-hopper halfcheetah}
VARIANTS=${VARIANTS:-base}
X=(); [ "${TINY:-0}" = 1 ] && X=(--tiny)
RUNS=()
for r in $ROBOTS; do
  for v in $VARIANTS; do
    name=${v%%:*}; flags=$(spec_flags "$v")
    run=$r; [ "$name" != base ] && run=${r}_$name
    RUNS+=($run)
    limited "zsl run --robot $r --tasks ${TASKS:-walk,jump} --out $O/$run --no-progress --force ${X[*]} ${EXTRA:-} $flags" > $O/run_$run.log 2>&1 &
  done
done
wait
for r in "${RUNS[@]}"; do
  rm -f $O/$r/data.npz   # the results, not the 100,000 tuples
  echo "== $r"; grep -E "^\[|Error" $O/run_$r.log | tail -6
done
python3 - "$O" "${RUNS[@]}" <<'PY'
import json, os, sys
o, robots = sys.argv[1], sys.argv[2:]
print(f'{"run":<20}{"task":<6}{"return":>9}{"random":>9}{"model":>9}'
      f'{"dist m":>8}{"rnd m":>8}{"z mean":>8}{"z max":>8}{"fit s":>7}'
      f'{"train s":>8}{"len":>6}{"m len":>6}{"rep@10":>8}')
for r in robots:
  try:
    s = json.load(open(os.path.join(o, r, 'summary.json')))
  except OSError:
    print(f'{r:<20}(no summary)'); continue
  for t, res in s['tasks_results'].items():
    e = res['eval']; p, q, m = e['policy'], e['random'], e['model']
    print(f'{r:<20}{t:<6}{p["return_mean"]:>9.3g}{q["return_mean"]:>9.3g}'
          f'{m["return_mean"]:>9.3g}{p["distance_mean"]:>8.2f}'
          f'{q["distance_mean"]:>8.2f}{p["height_mean"]:>8.3f}'
          f'{p["height_max"]:>8.3f}{s["timings"]["fit_s"]:>7.0f}'
          f'{res["train_s"]:>8.0f}{p["length_mean"]:>6.0f}'
          f'{m["length_mean"]:>6.0f}'
          f'{rep if (rep := e.get("replay", {}).get("mse", {}).get("10")) is not None else float("nan"):>8.3f}')
PY
finish
