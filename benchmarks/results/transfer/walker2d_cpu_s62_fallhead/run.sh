# Issue 7: the fall head on walker2d (untried beyond ant), under session
# 55's CPU protocol: K = 3 fit seed 1, 6 epochs, the MOPO-style setting with
# the fall cost of 35, PPO seeds 1, 11 and 12, with and without the head.
# Session 62 ran `bash run.sh` alone on the 2-core CPU, then `bash run2.sh`.
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
H=$(cd "$(dirname "$0")" && pwd); D=/tmp/w2d62; mkdir -p $D
C="--robot walker2d --work-dir $D/w --fit-epochs 6 --seed 1 --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir $H/res"
cd /tmp
$PY $B $C --label mopo_fall35 > $H/base_p1.log 2>&1   # collects, fits the K = 3 ensemble
( $PY $B $C --fall-head --label mopo_fall35_fallhead > $H/head_p1.log 2>&1
  for p in 11 12; do $PY $B $C --fall-head --label mopo_fall35_fallhead --ppo-seed $p > $H/head_p$p.log 2>&1; done ) &
for p in 11 12; do $PY $B $C --label mopo_fall35 --ppo-seed $p > $H/base_p$p.log 2>&1; done
wait
