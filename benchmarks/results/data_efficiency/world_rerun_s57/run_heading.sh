PY=${PY:-python}
B=$(cd "$(dirname "$0")/../../.." && pwd)/data_efficiency.py
for pair in "0 1" "2"; do
  for s in $pair; do
    $PY $B --robot ant --baseline --seed $s --velocity-frame heading --out-dir /tmp/deh/runs > base$s.log 2>&1 &
  done
  wait
done
echo done > done
