#!/usr/bin/env bash
# Issue 3: why does halfcheetah's 100-step open loop stall at validation
# L_seq ~0.28 while training L_seq falls to 0.07? Regularisation, ensemble and
# 4x the data, side by side on one GPU (their windows/s are not solo figures).
#   OUT=... bash benchmarks/gpu/fit_sweep.sh        (TINY=1: CPU dry run)
source "$(dirname "$0")/common.sh"
if [ "${TINY:-0}" = 1 ]; then S=2000; BIG=4000; E=(--tiny); K=(); else
  S=105000; BIG=420000; E=(--epochs ${EPOCHS:-25} --patience 100)
  K=(--epochs 12)  # an epoch of 5 members costs about 5 of one
fi
zsl collect --robot halfcheetah --steps $S --seed 0 --out $O/hc.npz --no-progress > $O/collect_hc.log 2>&1 &
zsl collect --robot ant --steps $S --seed 0 --out $O/ant.npz --no-progress > $O/collect_ant.log 2>&1 &
zsl collect --robot halfcheetah --steps $BIG --seed 1 --out $O/hc_big.npz --no-progress > $O/collect_hc_big.log 2>&1 &
wait
fit() {  # label data robot flags...
  local label=$1 data=$2 robot=$3; shift 3
  timeout $(left) python3 $R/benchmarks/fit.py --data $data --robot $robot "${E[@]}" \
    --label $label --verbose --out $O/fit_$label.json "$@" > $O/fit_$label.log 2>&1 &
}
fit hc_default $O/hc.npz halfcheetah
fit hc_wd0.03 $O/hc.npz halfcheetah --weight-decay 0.03
fit hc_wd0.3 $O/hc.npz halfcheetah --weight-decay 0.3
fit hc_h128 $O/hc.npz halfcheetah --hidden 128
fit hc_h512 $O/hc.npz halfcheetah --hidden 512
fit hc_k5 $O/hc.npz halfcheetah --members 5 "${K[@]}"
fit hc_4x $O/hc_big.npz halfcheetah
fit ant_default $O/ant.npz ant
fit ant_k5 $O/ant.npz ant --members 5 "${K[@]}"
fit hc_wd1 $O/hc.npz halfcheetah --weight-decay 1   # session 33: 1 helped ant's CPU fit
fit ant_wd1 $O/ant.npz ant --weight-decay 1
wait
python3 - "$O" <<'PY' | tee $O/table.txt
import glob, json, os, re, sys
print(f'{"label":<12}{"epochs":>7}{"best val_seq":>13}{"train_seq":>10}{"val_single":>11}   open loop 1/10/50/100')
for log in sorted(glob.glob(os.path.join(sys.argv[1], 'fit_*.log'))):
  label = os.path.basename(log)[4:-4]
  rows = [tuple(map(float, m.groups())) for m in (re.search(
      r'epoch (\d+): loss \S+ train_seq (\S+) val_seq (\S+) val_single (\S+)', l)
      for l in open(log)) if m]
  if not rows:
    print(f'{label:<12} no epochs: ' + open(log).read()[-200:].replace('\n', ' ')); continue
  best = min(rows, key=lambda r: r[2])
  ol = ''
  if os.path.exists(log[:-4] + '.json'):
    mse = json.load(open(log[:-4] + '.json'))['results'][0]['open_loop']['model']
    ol = ' / '.join('n/a' if v is None else f'{v:.3g}' for v in mse.values())
  print(f'{label:<12}{len(rows):>7}{best[2]:>8.4f} ({int(best[0]) + 1:>2}){rows[-1][1]:>10.4f}{rows[-1][3]:>11.4f}   {ol}')
PY
finish
