"""benchmarks/throughput.py and divergence.py end to end at tiny sizes."""

import importlib.util
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_throughput_tiny(tmp_path):
  spec = importlib.util.spec_from_file_location(
      'throughput', ROOT / 'benchmarks' / 'throughput.py')
  mod = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(mod)
  out = tmp_path / 't.json'
  res = mod.main(['--robots', 'hopper', '--batch-sizes', '2', '--steps', '3',
                  '--repeats', '1', '--no-brax', '--collect-batch-sizes', '',
                  '--out', str(out)])
  (row,) = json.loads(out.read_text())['rows']
  assert row == res['rows'][0]
  assert res['device'] == 'cpu' and res['backend'] == 'cpu'
  assert row['robot'] == 'hopper' and row['batch'] == 2
  # Our default (fast Newton) and the XML's solver, both timed.
  assert row['ours_sps'] > 0 and row['xml_sps'] > 0
  assert row['ours_over_pybullet'] == row['ours_sps'] / 3.7e3


def test_divergence_tiny():
  spec = importlib.util.spec_from_file_location(
      'divergence', ROOT / 'benchmarks' / 'divergence.py')
  mod = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(mod)
  rep = mod.main(['--robot', 'hopper', '--steps', '2', '--num-envs', '2'])
  for label in ('xml', 'fast'):
    assert not rep[label]['nan']
    assert set(rep[label]['stats']) == set(mod.SHOWN)
  # Same resets: the two settings start from the same state and differ by
  # little after one step.
  assert 0 <= rep['difference'][1] < 0.1
  # The robot against itself, its first action nudged: identical without a
  # nudge, apart with one.
  same = mod.main(['--robot', 'hopper', '--steps', '2', '--num-envs', '2',
                   '--mode', 'perturb', '--eps', '0'])
  assert same['difference'][1] == 0.0
  nudged = mod.main(['--robot', 'hopper', '--steps', '2', '--num-envs', '2',
                     '--mode', 'perturb', '--eps', '0.5'])
  assert nudged['difference'][1] > 0.0
