#!/usr/bin/env bash
# Issue 4: why does the hopper lunge of the CPU runs (RESULTS.md, "Hopper at
# CPU sizes") not appear on the GPU? Separates the machine from the sizes:
# the CPU run's own policy and model (CPU=folder holding model/, A/policy/
# and hopper.npz, copied from that run) are re-evaluated, retrained and
# refitted on the GPU, under jax's default matmul precision (TF32 on an
# H100) and under JAX_DEFAULT_MATMUL_PRECISION=highest (full float32, as on
# the CPU); then `zsl run` at the GPU preset under both. Side by side on one
# card: returns, not timings.
#   CPU=runs/carry OUT=... bash benchmarks/gpu/precision.sh   (TINY=1: CPU;
#   PIPELINE=0: without the zsl run pair)
CPU=$(cd "${CPU:-$(dirname "$0")/../../runs/carry}" && pwd) || exit  # before common.sh's cd
source "$(dirname "$0")/common.sh"
# The CPU run's settings (RESULTS.md): run A's PPO, the GRU-128 n = 50 fit.
P="--steps 300000 --ppo num_envs=128 --ppo batch_size=128 --ppo num_minibatches=8 --ppo num_evals=6 --ppo episode_length=400"
FIT="--hidden 128 --decoder 128 --seq-len 50 --epochs 30 --patience 5 --windows-per-epoch 8192"
RUN=""; EV=""
if [ "${TINY:-0}" = 1 ]; then
  P="--tiny"; FIT="--hidden 16 --decoder 16 --seq-len 10 --epochs 1 --windows-per-epoch 64"
  RUN="--tiny"; EV="--episodes 2 --episode-length 20"
fi
job() {  # label precision (default|highest) shell commands
  local label=$1 prec=$2; shift 2
  (
    [ "$prec" = highest ] && export JAX_DEFAULT_MATMUL_PRECISION=highest
    limited "$*" > $O/$label.log 2>&1
    echo "[$label] rc $? at $(elapsed) s"
  ) &
}
ev() {  # policy model json: the MJX check of run A's evaluation
  echo "zsl eval --policy $1 --robot hopper --task walk --model $2 $EV --out $3"
}
for prec in default highest; do
  # 1: the CPU's policy and model as they are, only evaluated here.
  job eval_cpu_policy_$prec $prec "$(ev $CPU/A/policy $CPU/model $O/eval_cpu_policy_$prec.json)"
  # 2: PPO on the GPU inside the CPU's model.
  job train_cpu_model_$prec $prec "zsl train --model $CPU/model --task walk $P --no-progress --out $O/A_$prec; $(ev $O/A_$prec/policy $CPU/model $O/train_cpu_model_$prec.json)"
  # 3: the same data fitted on the GPU, then 2.
  job refit_$prec $prec "zsl fit --data $CPU/hopper.npz --out $O/model_$prec $FIT --no-progress; zsl train --model $O/model_$prec --task walk $P --no-progress --out $O/R_$prec; $(ev $O/R_$prec/policy $O/model_$prec $O/refit_$prec.json)"
  # 4: the whole pipeline at the GPU preset (fit capped at 40 epochs).
  [ "${PIPELINE:-1}" = 1 ] && job run_$prec $prec "zsl run --robot hopper --tasks walk --out $O/run_$prec --no-progress --force --fit-epochs 40 $RUN"
done
wait
rm -f $O/run_*/data.npz
python3 - "$O" <<'PY' | tee $O/table.txt
import json, os, sys
o = sys.argv[1]
print(f'{"run":<26}{"dist m":>8}{"return":>9}{"len":>6}{"random m":>9}{"model ret":>10}{"rep@1":>7}{"rep@10":>7}')
for name in ('eval_cpu_policy', 'train_cpu_model', 'refit', 'run'):
  for prec in ('default', 'highest'):
    f = os.path.join(o, f'{name}_{prec}.json')
    if name == 'run':
      f = os.path.join(o, f'run_{prec}', 'summary.json')
    try:
      e = json.load(open(f))
    except OSError:
      print(f'{name + "_" + prec:<26}(no result)'); continue
    if name == 'run':
      e = e['tasks_results']['walk']['eval']
    p, q, m = e['policy'], e['random'], e['model']
    rep = e.get('replay', {}).get('mse', {})
    g = lambda k: rep.get(k) if rep.get(k) is not None else float('nan')
    print(f'{name + "_" + prec:<26}{p["distance_mean"]:>8.3f}{p["return_mean"]:>9.3g}'
          f'{p["length_mean"]:>6.0f}{q["distance_mean"]:>9.3f}{m["return_mean"]:>10.3g}'
          f'{g("1"):>7.3f}{g("10"):>7.3f}')
PY
finish
