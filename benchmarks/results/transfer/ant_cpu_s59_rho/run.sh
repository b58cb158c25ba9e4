# Issue 7: ant's heading-frame CPU protocol of session 58 (K = 3, the MOPO-style
# setting with the fall cost of 35, with and without the fall head) on data
# whose actions are correlated in time in half the envs (--action-correlation
# 0,0.9): does a model that has seen sustained pushes forecast the walk better?
# Session 59 ran `S=1 bash run.sh` and `S=2 bash run.sh` (fit 1's head with the fixed l2 of 1e-2 then, fit 2's chosen by the new default).
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}; S=${S:-1}; D=/tmp/antc$S
C="--robot ant --work-dir $D/w --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --action-correlation 0,0.9 --seed $S --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir $D/res"
cd /tmp
$PY $B $C --label mopo_fall35_n25_heading > $D/base_p$S.log 2>&1   # collects, fits the K = 3 ensemble
( $PY $B $C --fall-head --label mopo_fall35_fallhead2_n25_heading > $D/head_p$S.log 2>&1
  for p in 11 12; do $PY $B $C --fall-head --label mopo_fall35_fallhead2_n25_heading --ppo-seed $p > $D/head_p$p.log 2>&1; done ) &
for p in 11 12; do $PY $B $C --label mopo_fall35_n25_heading --ppo-seed $p > $D/base_p$p.log 2>&1; done
wait
echo done > $D/done
