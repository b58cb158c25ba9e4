B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
W="--robot humanoid --work-dir /tmp/hum56/work --fit-epochs 6 --seed 1 --option single"
cd /tmp
$PY $B $W --prepare > /tmp/hum56/prep.log 2>&1
$PY $B $W > /tmp/hum56/single_s1.log 2>&1 &
$PY $B $W --ppo-seed 11 > /tmp/hum56/single_s11.log 2>&1 &
wait
$PY $B $W --ppo-seed 12 > /tmp/hum56/single_s12.log 2>&1
echo done > /tmp/hum56/done
