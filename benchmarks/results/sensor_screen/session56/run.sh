S=$(cd "$(dirname "$0")/../../.." && pwd)/sensor_screen.py; PY=${PY:-python}; W=/tmp/ss56/w
cd /tmp
# data first (one collection per frame), then two fits at a time
$PY $S --variant paper --seq-len 25 --velocity-frame heading --work-dir $W > /tmp/ss56/h_paper.log 2>&1 &
$PY $S --variant paper --seq-len 25 --work-dir $W > /tmp/ss56/w_paper.log 2>&1 &
wait
$PY $S --variant gyro --seq-len 25 --velocity-frame heading --work-dir $W > /tmp/ss56/h_gyro.log 2>&1 &
$PY $S --variant gyro --seq-len 25 --work-dir $W > /tmp/ss56/w_gyro.log 2>&1 &
wait
$PY $S --summary $W --out /tmp/ss56/table.md > /tmp/ss56/summary.log 2>&1
echo done > /tmp/ss56/done
