# Issue 7: the forecast as a chain of short open loops (ModelEnv's
# reanchor_every, transfer.py --forecast-reanchor), against the 200-step
# open loop, on models fitted on this CPU in sessions 59 to 61 (their
# work dirs under /tmp; each run retrains PPO from the same seeds, which on
# one host repeats the recorded run, then adds the forecasts).
# N = 20 is the candidate named before the runs: the MOPO-style PPO trains
# on 20-step model episodes. 10 and 50 show the trend.
#   bash run.sh hc   # halfcheetah K = 3 fit 7, white and correlated data (session 59)
#   bash run.sh ant  # ant heading-frame K = 3 fit 5, data seed 0 (session 60), base and head
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
H=$(cd "$(dirname "$0")" && pwd); R="--forecast-reanchor 10,20,50"
cd /tmp
case $1 in
hc)
  for v in w c; do
    CORR=; [ $v = c ] && CORR="--action-correlation 0,0.9"
    C="--robot halfcheetah --work-dir /tmp/hc${v}7/w --eval-seed 0 --fit-epochs 8 --seed 7 --members 3 $CORR --forecasts episode,step --out-dir $H/hc_$v"
    for p in 1 11 12; do
      $PY $B $C $R --option penalty --dataset-starts 1.0 --ppo episode_length=20 --label penalty10_k3_ds_h20 --ppo-seed $p > $H/hc_${v}_p$p.log 2>&1
    done
  done ;;
ant)
  C="--robot ant --work-dir /tmp/anth5/w --data-seed 0 --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed 5 --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir $H/ant_d0"
  for p in 5 11 12; do
    $PY $B $C $R --label mopo_fall35_n25_heading --ppo-seed $p > $H/ant_base_p$p.log 2>&1
    $PY $B $C $R --fall-head --label mopo_fall35_fallhead_l2_n25_heading --ppo-seed $p > $H/ant_head_p$p.log 2>&1
  done ;;
esac
