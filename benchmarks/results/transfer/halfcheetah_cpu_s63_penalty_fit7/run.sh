# Issue 7: halfcheetah's MOPO-style setting with penalty 5 and 20 beside 10 on
# session 59's two CPU fits 7 (K = 3, 8 epochs, fit seed 7, eval seed 0),
# cached in /tmp/hcw7/w (white-noise data) and /tmp/hcc7/w (actions
# correlated in half the envs); their penalty-10 runs on PPO seeds 1, 11, 12
# are in ../halfcheetah_cpu_s59_rho_fit7/ (white/ and the folder itself).
#   bash run.sh 5 "1 11 12"; bash run.sh 20 "1 11 12 13 14"; bash run.sh 10 "13 14"
#   bash run.sh 15 "1 11 12 13 14 15 16 17"   # session 64
#   W=/tmp/hcc7/w CORR="--action-correlation 0,0.9" SUB=correlated bash run.sh 20 "1 11 12"
#   W=/tmp/hcc7/w CORR="--action-correlation 0,0.9" SUB=correlated bash run.sh 15 "1 11 12 13 14"   # session 64
#   python table.py > table.md
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
# OUT_DIR writes elsewhere (replay_cpu_s64 does), and FORECASTS="" records no
# forecasts beyond the members' mean.
H=${OUT_DIR:-$(cd "$(dirname "$0")" && pwd)}/${SUB:-}; mkdir -p $H
C="--robot halfcheetah --work-dir ${W:-/tmp/hcw7/w} --eval-seed 0 --fit-epochs 8 --seed 7 --members 3 ${CORR:-} ${FORECASTS---forecasts episode,step} --out-dir $H"
cd /tmp
for p in $2; do
  $PY $B $C --option penalty --penalty $1 --dataset-starts 1.0 --ppo episode_length=20 --label penalty$1_k3_ds_h20 --ppo-seed $p > $H/mopo$1_p$p.log 2>&1
done
