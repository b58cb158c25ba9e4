B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
W="--robot humanoid --work-dir /tmp/hum56/work --fit-epochs 6 --seed 1 --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20"
cd /tmp
sleep 45   # the data is collected by run.sh
$PY $B $W --label mopo > /tmp/hum56/mopo_s1.log 2>&1
for p in 11 12; do $PY $B $W --label mopo --ppo-seed $p > /tmp/hum56/mopo_s$p.log 2>&1; done
for p in "" 11 12; do $PY $B $W --fall-penalty 35 --label mopo_fall35 ${p:+--ppo-seed $p} > /tmp/hum56/fall35_s${p:-1}.log 2>&1; done
echo done > /tmp/hum56/done2
