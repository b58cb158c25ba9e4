PY=${PY:-python}
B=$(cd "$(dirname "$0")/../../.." && pwd)/data_efficiency.py
cd /tmp
for pair in "0 1" "2"; do
  for s in $pair; do
    $PY $B --robot ant --tuples 1000 --seed $s --velocity-frame heading --fit-epochs 40 --out-dir /tmp/deh1k/runs > /tmp/deh1k/m$s.log 2>&1 &
  done
  wait
done
echo done > /tmp/deh1k/done
