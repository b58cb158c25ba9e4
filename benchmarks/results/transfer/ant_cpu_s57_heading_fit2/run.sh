B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
C="--robot ant --work-dir /tmp/anth2/w --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed 2 --out-dir /tmp/anth2/res"
S="$C --option single"
M="$C --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20"
cd /tmp
$PY $B $S --prepare > /tmp/anth2/prep.log 2>&1
# the ensemble's fit beside the single model's PPO runs
( $PY $B $M --label mopo_n25_heading > /tmp/anth2/mopo_s1.log 2>&1
  for p in 11 12; do $PY $B $M --label mopo_n25_heading --ppo-seed $p > /tmp/anth2/mopo_s$p.log 2>&1; done ) &
for p in "" 11 12; do $PY $B $S --label n25_heading ${p:+--ppo-seed $p} > /tmp/anth2/single_s${p:-1}.log 2>&1; done
wait
for p in "" 11 12; do $PY $B $M --fall-penalty 35 --label mopo_fall35_n25_heading ${p:+--ppo-seed $p} > /tmp/anth2/fall35_s${p:-1}.log 2>&1 & 
  [ "$p" = 11 ] && wait; done
wait
echo done > /tmp/anth2/done
