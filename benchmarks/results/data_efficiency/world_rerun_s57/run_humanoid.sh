PY=${PY:-python}
B=$(cd "$(dirname "$0")/../../.." && pwd)/data_efficiency.py
for s in 0 1 2; do
  $PY $B --robot humanoid --baseline --seed $s --velocity-frame heading --out-dir /tmp/dehum/heading > h$s.log 2>&1 &
  $PY $B --robot humanoid --baseline --seed $s --out-dir /tmp/dehum/world > w$s.log 2>&1 &
  wait
done
echo done > done
