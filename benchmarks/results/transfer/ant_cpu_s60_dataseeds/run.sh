# Issue 7: is ant's CPU walk a property of one dataset? Sessions 57 to 60 fit
# every CPU ant model on data seed 0; the GPU's data differ (its arithmetic)
# and its policies stand. The fit-5 protocol of ant_cpu_s60_fit5/run.sh on
# data seeds 1 and 2 (DS=1, DS=2), fit seed 5, PPO seeds 5, 11, 12.
# Session 60 ran `DS=1 bash run.sh & DS=2 bash run.sh &` side by side.
B=/work/main/benchmarks/transfer.py; PY=/work/venv/bin/python; S=5; DS=${DS:-1}; D=/tmp/antd/d$DS
mkdir -p $D
C="--robot ant --work-dir $D/w --data-seed $DS --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed $S --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir $D/res"
cd /tmp
$PY $B $C --label mopo_fall35_n25_heading_data$DS > $D/base_p$S.log 2>&1   # collects, fits the K = 3 ensemble
( $PY $B $C --fall-head --label mopo_fall35_fallhead_l2_n25_heading_data$DS > $D/head_p$S.log 2>&1
  for p in 11 12; do $PY $B $C --fall-head --label mopo_fall35_fallhead_l2_n25_heading_data$DS --ppo-seed $p > $D/head_p$p.log 2>&1; done ) &
for p in 11 12; do $PY $B $C --label mopo_fall35_n25_heading_data$DS --ppo-seed $p > $D/base_p$p.log 2>&1; done
wait
echo done > $D/done
