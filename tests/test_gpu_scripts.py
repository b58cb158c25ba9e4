"""benchmarks/gpu/common.sh: what a GPU call brings back when it is cut off.

A device call that runs past its limit (or its session's time) is killed,
and only what is under $OUT then comes back; the sweep scripts tar their
results there at the end (`finish`), so common.sh also snapshots them every
SNAPSHOT_S seconds. These run small shell scripts that source it, no GPU.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import tarfile
import time

import pytest

COMMON = pathlib.Path(__file__).resolve().parents[1] / 'benchmarks' / 'gpu' / \
    'common.sh'

pytestmark = pytest.mark.skipif(
    subprocess.run(['which', 'bash'], capture_output=True).returncode != 0,
    reason='needs bash')


def _stub_python(tmp_path, body: str = 'echo stub') -> str:
  """A PATH whose python3 is a shell stub running ``body``: common.sh's one
  python3 call at source time writes versions.txt (importing jax, brax,
  mujoco: seconds), and the sweep scripts' runs are what a test checks."""
  stub = tmp_path / 'bin'
  stub.mkdir(exist_ok=True)
  (stub / 'python3').write_text(f'#!/bin/sh\n{body}\n')
  (stub / 'python3').chmod(0o755)
  return f'{stub}{os.pathsep}{os.environ["PATH"]}'


def _run(tmp_path, name: str, body: str, timeout: float, snapshot_s: int):
  script = tmp_path / f'{name}.sh'
  script.write_text(f'source {COMMON}\n{body}\n')
  env = dict(os.environ, NAME=name, O=str(tmp_path / name),
             OUT=str(tmp_path / 'out'), SNAPSHOT_S=str(snapshot_s),
             PATH=_stub_python(tmp_path))
  t0 = time.monotonic()
  # A pipe, as the device tool reads a call's output: the detached loop
  # must not hold it open after the script ends.
  proc = subprocess.run(['timeout', str(timeout), 'bash', str(script)],
                        env=env, stdout=subprocess.PIPE,
                        stderr=subprocess.STDOUT, text=True, timeout=120)
  return proc, time.monotonic() - t0, tmp_path / 'out'


def _names(path: pathlib.Path) -> set[str]:
  with tarfile.open(path) as tar:
    return {os.path.basename(m.name) for m in tar.getmembers()}


def test_cut_off_call_keeps_its_snapshot(tmp_path):
  proc, _, out = _run(tmp_path, 'cut', 'echo done > $O/run_1.json\n'
                      'sleep 60\nfinish', timeout=6, snapshot_s=1)
  assert proc.returncode == 124  # killed by timeout, finish never ran
  time.sleep(1.5)  # the loop notices within a second that the shell is gone
  assert not (out / 'cut.tgz').exists()
  assert 'run_1.json' in _names(out / 'cut.partial.tgz')
  assert not (out / 'cut.partial.tgz.tmp').exists()


def test_finished_call_leaves_one_tarball(tmp_path):
  # A bare `wait` (transfer.sh's, after its background robots) must not wait
  # for the snapshot loop, and the loop must not outlive the script.
  proc, wall, out = _run(tmp_path, 'whole', 'sleep 1 & wait\n'
                         'echo done > $O/run_1.json\nsleep 3\nfinish',
                         timeout=60, snapshot_s=1)
  assert proc.returncode == 0, proc.stdout
  assert wall < 20, wall
  assert 'results in' in proc.stdout
  assert 'run_1.json' in _names(out / 'whole.tgz')
  time.sleep(1.5)
  assert sorted(p.name for p in out.iterdir()) == ['whole.tgz']


def test_transfer_option_flags(tmp_path):
  # transfer.sh's NAME:FLAGS options: "=" after a flag becomes a space and
  # "+" joins flags, each option's runs under a label of their own.
  calls = tmp_path / 'calls.txt'
  env = dict(os.environ, O=str(tmp_path / 'o'), OUT=str(tmp_path / 'out'),
             SNAPSHOT_S='0', ROBOTS='hopper', SEED='3', TINY='1',
             OPTIONS='single penalty:--dataset-starts=1.0+--ppo=episode_length=20',
             FLAGS='--velocity-frame heading',
             PATH=_stub_python(tmp_path, f'echo "$@" >> {calls}'))
  proc = subprocess.run(['bash', str(COMMON.parent / 'transfer.sh')], env=env,
                        capture_output=True, text=True, timeout=60)
  assert proc.returncode == 0, proc.stdout + proc.stderr
  runs = [line.split() for line in calls.read_text().splitlines()
          if 'transfer.py' in line and '--summary' not in line
          and '--prepare' not in line]
  by_option = {r[r.index('--option') + 1]: r for r in runs}
  assert sorted(by_option) == ['penalty', 'single']
  pen = ' '.join(by_option['penalty'])
  assert '--dataset-starts 1.0 --ppo episode_length=20' in pen
  assert '--label penalty_dataset_starts_1_0_ppo_episode_length_20' in pen
  assert '--label' not in by_option['single']
  assert all('--seed 3' in ' '.join(r) and '--tiny' in r for r in runs)
  # FLAGS reach every transfer.py command, the fits' included.
  every = [line for line in calls.read_text().splitlines()
           if 'transfer.py' in line and '--summary' not in line]
  assert len(every) == len(runs) + 2  # + the single and mean fits
  assert all('--velocity-frame heading' in line for line in every)


@pytest.mark.parametrize('parallel', ['0', '1'])
def test_transfer_parallel_options(tmp_path, parallel):
  # PARALLEL=1: the ensemble's options run side by side (each starts before
  # any ends); by default one after another.
  calls = tmp_path / 'calls.txt'
  prep = tmp_path / 'prepare.txt'
  body = (f'case "$*" in *--prepare*) echo "$*" >> {prep}; exit 0;; '
          f'*transfer.py*--option*) ;; *) exit 0;; esac\n'
          f'echo start >> {calls}; sleep 1; echo end >> {calls}')
  env = dict(os.environ, O=str(tmp_path / 'o'), OUT=str(tmp_path / 'out'),
             SNAPSHOT_S='0', ROBOTS='ant', TINY='1', PARALLEL=parallel,
             OPTIONS='penalty penalty:--fall-head threshold',
             PATH=_stub_python(tmp_path, body))
  proc = subprocess.run(['bash', str(COMMON.parent / 'transfer.sh')], env=env,
                        capture_output=True, text=True, timeout=60)
  assert proc.returncode == 0, proc.stdout + proc.stderr
  events = calls.read_text().split()
  assert events.count('start') == 3 and events.count('end') == 3
  # No option is single, so only the ensemble is fitted (and collects).
  fits = prep.read_text().splitlines()
  assert len(fits) == 1 and '--option mean' in fits[0], fits
  if parallel == '1':
    assert events[:3] == ['start'] * 3
  else:
    assert events == ['start', 'end'] * 3


def test_data_efficiency_flags(tmp_path):
  # data_efficiency.sh: FLAGS reach the baselines and the model runs, EXTRA
  # the model runs only.
  calls = tmp_path / 'calls.txt'
  env = dict(os.environ, O=str(tmp_path / 'o'), OUT=str(tmp_path / 'out'),
             DIR=str(tmp_path / 'runs'), SNAPSHOT_S='0', ROBOTS='ant',
             SEEDS='1', TINY='1', FLAGS='--velocity-frame heading',
             EXTRA='--members 2',
             PATH=_stub_python(tmp_path, f'echo "$@" >> {calls}'))
  proc = subprocess.run(['bash', str(COMMON.parent / 'data_efficiency.sh')],
                        env=env, capture_output=True, text=True, timeout=60)
  assert proc.returncode == 0, proc.stdout + proc.stderr
  runs = [line for line in calls.read_text().splitlines()
          if 'data_efficiency.py' in line]
  base = [r for r in runs if '--baseline' in r]
  model = [r for r in runs if '--baseline' not in r]
  assert len(base) == 1 and len(model) == 1
  assert all('--velocity-frame heading' in r and '--tiny' in r for r in runs)
  assert '--members 2' in model[0] and '--members' not in base[0]


def test_spec_flags(tmp_path):
  # The NAME:FLAGS rule pipelines.sh's VARIANTS and transfer.sh's OPTIONS
  # share: "+" joins flags, a bare NAME has none.
  proc, _, _ = _run(tmp_path, 'spec', 'echo "[$(spec_flags a:--x=1+--y=2)]"\n'
                    'echo "[$(spec_flags base)]"\necho "[$(spec_flags b:--z)]"',
                    timeout=30, snapshot_s=0)
  assert proc.returncode == 0, proc.stdout
  assert proc.stdout.splitlines()[-3:] == ['[--x=1 --y=2]', '[]', '[--z]']
