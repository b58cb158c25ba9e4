# Issue 7: PPO trained with the model restarted from its own prediction
# every 20 steps (transfer.py --reanchor-every 20), in 200-step episodes
# from MJX resets, against the same without it, on the CPU fits of run.sh.
# The forecast of a reanchor-trained policy is chained the same way.
#   bash train.sh hc ; bash train.sh ant
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
H=$(cd "$(dirname "$0")" && pwd); R="--forecast-reanchor 20"
cd /tmp
case $1 in
hc)
  C="--robot halfcheetah --work-dir /tmp/hcw7/w --eval-seed 0 --fit-epochs 8 --seed 7 --members 3 --out-dir $H/train_hc_w --option penalty"
  for p in 1 11 12; do
    $PY $B $C $R --label penalty10_k3 --ppo-seed $p > $H/train_hc_plain_p$p.log 2>&1
    $PY $B $C $R --reanchor-every 20 --label penalty10_k3_reanchor20 --ppo-seed $p > $H/train_hc_re_p$p.log 2>&1
  done ;;
ant)
  C="--robot ant --work-dir /tmp/anth5/w --data-seed 0 --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed 5 --members 3 --option penalty --fall-penalty 35 --out-dir $H/train_ant_d0"
  for p in 5 11 12; do
    $PY $B $C $R --label penalty_fall35_n25_heading --ppo-seed $p > $H/train_ant_plain_p$p.log 2>&1
    $PY $B $C $R --reanchor-every 20 --label penalty_fall35_n25_heading_reanchor20 --ppo-seed $p > $H/train_ant_re_p$p.log 2>&1
  done ;;
esac
