"""benchmarks/action_correlation.py end to end at tiny sizes."""

from __future__ import annotations

import importlib.util
import json
import math
import pathlib

BENCH = pathlib.Path(__file__).resolve().parents[1] / 'benchmarks'


def test_action_correlation_tiny(tmp_path, capsys):
  spec = importlib.util.spec_from_file_location(
      'bench_action_correlation', BENCH / 'action_correlation.py')
  mod = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(mod)
  out = tmp_path / 'ac.json'
  result = mod.main(['--tiny', '--out', str(out)])
  assert json.loads(out.read_text()) == json.loads(json.dumps(result))
  assert result['device'] == 'cpu' and result['backend'] == 'cpu'
  # Every (fit on, evaluated on) pair, each with a finite error per horizon.
  pairs = [(c['fit_on'], c['eval_on']) for c in result['cells']]
  assert pairs == [('0', '0'), ('0', '0.9'), ('0.9', '0'), ('0.9', '0.9')]
  for c in result['cells']:
    assert c['windows'] > 0
    assert all(math.isfinite(v) and v >= 0 for v in c['mse'].values())
  assert set(result['data']) == {'0', '0.9'}
  assert result['fits']['0.9']['best_val'] > 0
  # The fitted model's config, not the unsized default.
  assert result['model_config']['robot'] == result['robot']
  assert result['model_config']['state_size'] > 0
  assert '| 0.9 | 0 |' in capsys.readouterr().out
