"""benchmarks/jump_table.py on planted run summaries: the verdicts."""

from __future__ import annotations

import importlib.util
import json
import pathlib

BENCH = pathlib.Path(__file__).resolve().parents[1] / 'benchmarks'


def _load():
  spec = importlib.util.spec_from_file_location(
      'bench_jump_table', BENCH / 'jump_table.py')
  mod = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(mod)
  return mod


def _fig(z_mean, z_max, ret=0.0, length=50.0):
  return {'return_mean': ret, 'distance_mean': 0.1, 'height_mean': z_mean,
          'height_max': z_max, 'length_mean': length}


def _eval(jump, rnd):
  return {'policy': jump, 'random': rnd, 'model': _fig(1.0, 1.0, 99.0, 400),
          'replay': {'mse': {'10': 0.25}}}


def _summary(robot, seed, tasks, device='NVIDIA H200'):
  return {'robot': robot, 'seed': seed, 'device': device,
          'model': {'best_val': 0.07, 'best_epoch': 3},
          'timings': {'fit_s': 10.0},
          'tasks_results': {t: {'eval': e} for t, e in tasks.items()}}


def _write(path, obj):
  path.parent.mkdir(parents=True, exist_ok=True)
  path.write_text(json.dumps(obj))


def test_jump_table_verdicts(tmp_path):
  jt = _load()
  runs, de = tmp_path / 'jump', tmp_path / 'de'
  rnd = _fig(1.17, 1.25)
  # Walk from the data-efficiency file of the same robot and seed: the jump
  # stands higher than both on both counts.
  _write(runs / 'hopper_s1' / 'summary.json', _summary(
      'hopper', 1, {'jump': _eval(_fig(1.32, 1.39, -7.2), rnd)}))
  _write(de / 'model_hopper_walk_n100000_s1.json', {
      'kind': 'model', 'robot': 'hopper', 'tuples': 100_000, 'seed': 1,
      'eval': {'policy': _fig(1.17, 1.32)}})
  # Another data size must not be taken for the walk (it would fail both).
  _write(de / 'model_hopper_walk_n1000_s1.json', {
      'kind': 'model', 'robot': 'hopper', 'tuples': 1_000, 'seed': 1,
      'eval': {'policy': _fig(1.9, 1.9)}})
  # Walk in the same run: above on the mean, below the walk's peak.
  _write(runs / 'walker2d_s0' / 'summary.json', _summary('walker2d', 0, {
      'walk': _eval(_fig(1.22, 1.50), rnd),
      'jump': _eval(_fig(1.25, 1.44), rnd)}))
  # Both tasks, the walk judged under the jump's rule too: that one counts
  # (under its own rule it peaks higher, 1.50, and would fail the max).
  jump_eval = _eval(_fig(1.25, 1.44), rnd)
  jump_eval['others'] = {'walk': dict(_fig(1.22, 1.30), policy_task='walk')}
  _write(runs / 'walker2d_s1' / 'summary.json', _summary('walker2d', 1, {
      'walk': _eval(_fig(1.22, 1.50), rnd), 'jump': jump_eval}))
  # No walk anywhere: judged against random alone, and said so.
  _write(runs / 'ant_s2' / 'summary.json', _summary(
      'ant', 2, {'jump': _eval(_fig(0.70, 1.30), _fig(0.71, 1.12))}, 'cpu'))
  # A walk-only run is no jump run.
  _write(runs / 'ant_walk' / 'summary.json', _summary(
      'ant', 0, {'walk': _eval(_fig(1, 1), rnd)}))
  res = jt.main([str(runs), '--walk', str(de), '--out',
                 str(tmp_path / 't.md')])
  got = {(r['robot'], r['seed']): r for r in res['rows']}
  assert set(got) == {('hopper', 1), ('walker2d', 0), ('walker2d', 1),
                      ('ant', 2)}
  w1 = got[('walker2d', 1)]
  assert w1['walk_source'] == 'same run, jump rule'
  assert (w1['passes_mean'], w1['passes_max']) == (True, True)
  assert '| 1.22 / 1.30 (jump rule) |' in res['table']
  h, w, a = got[('hopper', 1)], got[('walker2d', 0)], got[('ant', 2)]
  assert (h['passes_mean'], h['passes_max']) == (True, True)
  assert h['walk_z'] == (1.17, 1.32)
  assert h['walk_source'] == 'model_hopper_walk_n100000_s1.json'
  assert (w['passes_mean'], w['passes_max']) == (True, False)
  assert w['walk_source'] == 'same run'
  assert (a['passes_mean'], a['passes_max']) == (False, True)
  assert not a['walk_compared']
  assert ('| hopper | 1 | NVIDIA H200 | 0.070 (3) | -7.2 | 0.0 | 99 | 0.10 | '
          '1.32 / 1.39 | 1.17 / 1.25 | 1.17 / 1.32 | 50 / 50 / 400 | 0.250 | '
          'yes / yes | 1.55: no (random no, walk no) |') in res['table']
  assert 'no / yes (no walk run) | 1.05: yes (random yes) |' in res['table']
  assert a['walk_reached'] is None and h['walk_reached'] is False
  # Hopper's jump ends at 1.25 + 0.3 m, ant's at 0.75 + 0.3 m.
  assert (h['threshold'], h['reached']) == (1.55, False)
  assert (a['threshold'], a['reached']) == (1.05, True)
  assert a['random_reached'] and not h['random_reached']
  assert res['table'].endswith('4 runs: the base rises above the other '
                               "policies' on the maximum in 3, on mean and "
                               'maximum in 2; it passes the jump height in '
                               '1 (random actions in 1, the walk policy in '
                               '0).')
  assert (tmp_path / 't.md').read_text() == res['table'] + '\n'
