"""``zsl run`` end to end at tiny sizes: collect, fit, PPO per task, MJX eval."""

from __future__ import annotations

import json
import os
from importlib.metadata import version

from zsl_jax import cli
from zsl_jax.policy.train import load_policy


def test_zsl_run_tiny(tmp_path, capsys):
  out = str(tmp_path / 'run')
  # --fit-* flags override only what they name in the preset's fit.
  argv = ['run', '--robot', 'hopper', '--tasks', 'walk,jump', '--tiny',
          '--out', out, '--no-progress', '--fit-hidden', '16',
          '--fit-epochs', '1', '--fall-head']
  assert cli.main(argv) == 0
  printed = capsys.readouterr().out
  assert '[4/4]' in printed

  summary = json.load(open(os.path.join(out, 'summary.json')))
  assert summary['robot'] == 'hopper' and summary['preset'] == 'tiny'
  assert summary['backend'] == 'cpu' and summary['device'] == 'cpu'
  # Whether XLA was asked for deterministic GPU kernels (zsl asks unless
  # told not to, but in this process jax started first).
  assert isinstance(summary['xla_deterministic'], bool)
  assert summary['versions']['brax'] == version('brax')
  assert summary['data']['num_tuples'] >= 2000
  assert summary['data']['collected'] and os.path.exists(
      summary['data']['path'])  # OUT/data.npz (zsl run --data skips it)
  assert summary['velocity_frame'] == summary['data']['velocity_frame'] == \
      'world'
  assert summary['model_config']['hidden_size'] == 16
  assert summary['model_config']['decoder_layers'] == [32]  # the preset's
  # The fitted model's config, sizes filled in from the data.
  assert summary['model_config']['robot'] == 'hopper'
  assert summary['model_config']['state_size'] == 10  # hopper's sensors
  assert len(summary['model_config']['sensor_names']) == 10
  assert summary['model_config']['action_size'] == 3
  assert summary['fit_config']['max_epochs'] == 1
  assert summary['fit_config']['seq_len'] == 10
  # A fresh fit: all its epochs ran in this process (fit_s counts them).
  assert summary['model']['epochs_run'] == 1
  assert summary['model']['resumed_from'] is None
  for task in ('walk', 'jump'):
    res = summary['tasks_results'][task]
    ev = res['eval']
    for label in ('policy', 'random', 'model'):
      assert set(ev[label]) >= {'return_mean', 'distance_mean', 'height_max'}
    assert 'transfer_gap' in ev
    policy = load_policy(res['policy_path'])
    assert policy.robot == 'hopper' and policy.task == task
  # Each task's evaluation runs the other task's policy under its own rule,
  # from the same starts: a deterministic policy's episodes are the same
  # until one of the two rules ends them, and jump's ends at a fall too.
  walk, jump = (summary['tasks_results'][t]['eval'] for t in ('walk', 'jump'))
  assert set(walk['others']) == {'jump'} and set(jump['others']) == {'walk'}
  walk_in_jump = jump['others']['walk']
  assert walk_in_jump['policy_task'] == 'walk'
  assert walk_in_jump['length_mean'] <= walk['policy']['length_mean']
  assert walk_in_jump['height_max'] <= walk['policy']['height_max']
  # And the jump policy runs longer under the walk's rule (no height limit).
  assert walk['others']['jump']['length_mean'] >= jump['policy'][
      'length_mean']
  for name in ('learning_curve', 'paths', 'z'):
    assert os.path.getsize(summary['plots'][name]) > 1000
  assert os.path.isdir(os.path.join(out, 'model'))
  # --fall-head: fitted after the model, used by PPO and the forecasts.
  assert summary['fall_head']['train_fall_rate'] > 0
  assert os.path.exists(os.path.join(out, 'model', 'fall_head.npz'))
  assert walk['model_env_options']['fall_head']['fall_head'] is True

  # A finished run is not overwritten by accident.
  assert cli.main(argv) == 2
  assert 'summary.json' not in capsys.readouterr().out
