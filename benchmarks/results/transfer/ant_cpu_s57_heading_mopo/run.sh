B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
W="--robot ant --work-dir /tmp/anth/w --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed 1 --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --out-dir /tmp/anth57/res"
cd /tmp
$PY $B $W --label mopo_n25_heading > /tmp/anth57/mopo_s1.log 2>&1
for p in 11 12; do
  $PY $B $W --label mopo_n25_heading --ppo-seed $p > /tmp/anth57/mopo_s$p.log 2>&1 &
  $PY $B $W --fall-penalty 35 --label mopo_fall35_n25_heading --ppo-seed $p > /tmp/anth57/fall35_s$p.log 2>&1 &
  wait
done
$PY $B $W --fall-penalty 35 --label mopo_fall35_n25_heading > /tmp/anth57/fall35_s1.log 2>&1
echo done > /tmp/anth57/done
