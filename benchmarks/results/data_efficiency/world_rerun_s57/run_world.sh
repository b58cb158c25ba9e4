PY=${PY:-python}
B=$(cd "$(dirname "$0")/../../.." && pwd)/data_efficiency.py
while [ ! -e /tmp/deh/done ]; do sleep 5; done
for pair in "0 1" "2"; do
  for s in $pair; do
    $PY $B --robot ant --baseline --seed $s --out-dir /tmp/deh/runs_world > basew$s.log 2>&1 &
  done
  wait
done
echo done > donew
