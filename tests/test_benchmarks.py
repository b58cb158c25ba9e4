"""benchmarks/ppo_speed.py, data_efficiency.py and summarize.py end to end.

Tiny sizes on hopper throughout, with the same PPO preset, env counts and
episode lengths in every script, so the MJX programs (collect, PPO on the
real env, the MJX evaluation) are compiled once and then come from jax's
persistent cache (conftest.py).
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import pathlib
import sys

import numpy as np
import pytest

BENCH = pathlib.Path(__file__).resolve().parents[1] / 'benchmarks'


def _load(name: str):
  spec = importlib.util.spec_from_file_location(f'bench_{name}',
                                                BENCH / f'{name}.py')
  mod = importlib.util.module_from_spec(spec)
  # Registered first, as an import would: a dataclass's string annotations
  # are resolved through its module's entry in sys.modules.
  sys.modules[spec.name] = mod
  spec.loader.exec_module(mod)
  return mod


@pytest.fixture(scope='module')
def mods():
  return {n: _load(n) for n in ('data_efficiency', 'ppo_speed', 'summarize',
                                'model_step', 'fit_step', 'gru_step')}


@pytest.fixture(scope='module')
def out_dir(tmp_path_factory):
  return tmp_path_factory.mktemp('data_efficiency')


def _finite(*xs) -> bool:
  return all(isinstance(x, (int, float)) and math.isfinite(x) for x in xs)


def test_ppo_speed_tiny(mods, tmp_path):
  out = tmp_path / 'speed.json'
  # --real-steps gives MJX its own (here the default, cached) budget while
  # the cheap envs run twice as long.
  result = mods['ppo_speed'].main(['--tiny', '--steps', '960',
                                   '--real-steps', '480', '--envs',
                                   'real,model,model_nonet,zero',
                                   '--out', str(out)])
  assert json.loads(out.read_text()) == json.loads(json.dumps(result))
  assert result['device'] == 'cpu' and result['backend'] == 'cpu'
  # The XLA flags it ran under go beside the figures (a run without XLA's
  # command buffers is half as fast on a GPU: RESULTS, session 68).
  assert result['xla_flags'] == os.environ.get('XLA_FLAGS', '')
  (row,) = result['rows']
  assert row['num_envs'] == 8 and 'stand-in' in row['model_desc']
  for name in ('real', 'model', 'model_nonet', 'zero'):
    t = row[name]
    assert t['steps'] >= 480
    assert _finite(t['sps_train'], t['sps_wall'], t['compile_s'],
                   t['wall_to_n_s'])
    assert t['sps_train'] >= t['sps_wall'] > 0
  assert 480 <= row['real']['steps'] < 960 <= row['model']['steps']
  assert row['zero']['steps'] >= 960
  assert row['real_ppo_config']['num_timesteps'] == 480
  assert row['ppo_config']['num_timesteps'] == 960
  for k in ('model_over_real', 'model_over_zero', 'real_over_zero',
            'model_nonet_over_zero', 'model_over_model_nonet'):
    assert _finite(row[k]) and row[k] > 0
  with pytest.raises(SystemExit):
    mods['ppo_speed'].parse(['--envs', 'model,nonet'])


def test_ppo_speed_repeats_alternate_in_one_process(mods, tmp_path):
  out = tmp_path / 'speed.json'
  result = mods['ppo_speed'].main(['--tiny', '--envs', 'model,zero',
                                   '--repeats', '2', '--num-evals', '4',
                                   '--out', str(out)])
  (row,) = json.loads(out.read_text())['rows']
  first, second = row['repeats']
  # The second repeat runs the envs in reverse; JSON keeps the run order.
  assert list(first) == ['model', 'zero'] and list(second) == ['zero', 'model']
  assert row['model'] == first['model'] and row['zero'] == first['zero']
  each = [r['model']['sps_train'] / r['zero']['sps_train']
          for r in (first, second)]
  assert row['model_over_zero_each'] == pytest.approx(each)
  assert row['model_over_zero'] == pytest.approx(np.mean(each))
  for t in (r[e] for r in (first, second) for e in ('model', 'zero')):
    assert _finite(t['sps_train'])
    # Four progress calls: two stretches after the first (compiling) one,
    # which add up to the timed stretch and its rate.
    n, sps = t['interval_steps'], t['sps_train_intervals']
    assert len(n) == len(sps) == 2 and sum(n) == t['timed_steps']
    assert min(sps) > 0 and sum(n) / sum(
        k / v for k, v in zip(n, sps)) == pytest.approx(t['sps_train'])
  assert result['rows'][0]['model_over_zero'] == row['model_over_zero']
  for bad in (['--repeats', '0'], ['--pipeline', '--repeats', '2']):
    with pytest.raises(SystemExit):
      mods['ppo_speed'].parse(['--tiny', *bad])


def test_model_nonet_env_is_the_model_env_without_the_network(mods):
  import jax
  import jax.numpy as jnp
  from zsl_jax import envs
  ps = mods['ppo_speed']
  model = ps.stand_in_model('hopper', 32)
  variants = ps.env_variants(model, 'hopper', 'walk', envs.make('hopper'))
  env, full = variants['model_nonet'](), variants['model']()

  @jax.jit
  def run(rng):
    s = start = env.reset(rng)
    s_full = full.reset(rng)
    for t in range(3):
      a = jnp.sin(jnp.arange(env.action_size) + t)
      s = env.step(s, a)
    return start, s, s_full

  start, s, s_full = run(jax.random.PRNGKey(0))
  # It carries what the model env carries: the same state pytree and shapes.
  assert jax.tree.structure(s.pipeline_state) == jax.tree.structure(
      s_full.pipeline_state)
  for a, b in zip(jax.tree.leaves(s.pipeline_state),
                  jax.tree.leaves(s_full.pipeline_state)):
    assert a.shape == b.shape and a.dtype == b.dtype
  # Its prediction is the cheap nudge, and the env's own work still runs:
  # the step count, the fall rule (upright near the real start), positions.
  x = np.asarray(start.obs)
  for t in range(3):
    a = np.sin(np.arange(env.action_size) + t)
    x = 0.99 * x + 0.01 * np.resize(a, x.shape)
  np.testing.assert_allclose(s.obs, x, rtol=1e-5, atol=1e-6)
  assert int(s.pipeline_state.steps) == 3 and float(s.done) == 0.0
  np.testing.assert_allclose(float(s.metrics['z_position']),
                             x[env.spec.index('z')], rtol=1e-6)


def test_model_step_tiny(mods, tmp_path):
  out = tmp_path / 'step.json'
  hlo = tmp_path / 'hlo'
  # In PPO's training wrappers (the auto-reset's selects count), with the
  # step loops' HLO written out.
  result = mods['model_step'].main(['--tiny', '--robot', 'hopper', '--wrap',
                                    '--hlo-dir', str(hlo), '--out', str(out)])
  assert json.loads(out.read_text()) == json.loads(json.dumps(result))
  (row,) = result['rows']
  assert row['batch'] == 4 and result['hidden'] == 32 and result['wrapped']
  assert set(row) >= {'model', 'model_flax', 'model_gemm', 'model_nonet',
                      'model_f32', 'model_bf16', 'zero'}
  assert 'model_tf32' not in row  # a CPU has no TF32 products
  assert 'model_pallas' not in row  # nor a Pallas kernel to time
  for gpu_only in ('model_tf32', 'model_pallas'):  # refused, not an XLA error
    for mod in ('model_step', 'ppo_speed'):
      with pytest.raises(SystemExit):
        mods[mod].parse(['--envs', f'model,{gpu_only}'])
  for name in ('model', 'model_flax', 'model_gemm', 'model_nonet', 'zero'):
    text = (hlo / f'hopper_{name}_B4.hlo.txt').read_text()
    assert text.startswith('HloModule')
    assert mods['model_step'].launches(text) == row[name]['launches']
  for name in ('model', 'model_flax', 'model_nonet', 'zero'):
    t = row[name]
    assert _finite(t['us_per_step'], t['sps'], t['compile_s'])
    assert t['us_per_step'] > 0 and t['launches'] > 0
  # The fused GRU launches fewer kernels than flax's, for the same function,
  # and the network's kernels are on top of the env's own.
  assert row['model']['launches'] < row['model_flax']['launches']
  assert row['zero']['launches'] <= row['model_nonet']['launches'] < \
      row['model']['launches']
  assert _finite(row['model_extra_us'], row['model_flax_extra_us'],
                 row['model_nonet_extra_us'])


def test_gru_step_tiny(mods, tmp_path):
  out = tmp_path / 'gru_step.json'
  result = mods['gru_step'].main(['--tiny', '--out', str(out)])
  assert json.loads(out.read_text()) == json.loads(json.dumps(result))
  assert result['interpret'] and result['hidden'] == 64
  assert [(r['inputs'], r['batch']) for r in result['rows']] == [(3, 32),
                                                                 (17, 32)]
  for row in result['rows']:
    assert row['best'] in ('16x32x16:w4:s2', '32x32x32:w4:s2')
    for name in ('16x32x16:w4:s2', '32x32x32:w4:s2'):
      t = row[name]
      assert _finite(t['us_per_step'], t['xla_over_kernel'])
      assert t['max_abs_diff_1_step'] < 1e-5  # the same step
  cfg = mods['gru_step'].parse_config('128x64x32:w8')
  assert (cfg.block_rows, cfg.block_cols, cfg.block_k, cfg.num_warps,
          cfg.num_stages) == (128, 64, 32, 8, 2)
  with pytest.raises(SystemExit):
    mods['gru_step'].parse(['--configs', '64x64'])


def test_fit_step_tiny(mods, tmp_path):
  out = tmp_path / 'fit_step.json'
  result = mods['fit_step'].main(['--tiny', '--robot', 'hopper', '--out',
                                  str(out)])
  assert json.loads(out.read_text()) == json.loads(json.dumps(result))
  assert result['batch'] == 4 and result['seq_len'] == 5
  assert list(result['cells']) == ['fused', 'fused_gemm', 'flax']
  for t in result['cells'].values():
    assert _finite(t['ms'], t['compile_s']) and t['ms'] > 0
  assert result['cells']['fused']['over_first'] == 1.0
  with pytest.raises(SystemExit):
    mods['fit_step'].parse(['--cells', 'fused,lstm'])


def test_model_flax_env_is_the_same_env(mods):
  import jax
  import jax.numpy as jnp
  envs = mods['model_step'].make_envs('hopper', 'walk', 32, 0)
  fused = envs['model']
  assert fused.self_model.config.net.gru == 'fused'
  assert envs['model_flax'].self_model.config.net.gru == 'flax'
  assert envs['model_gemm'].self_model.config.net.gru == 'fused_gemm'
  # The same function whatever the cell or (on a CPU, which computes every
  # preset in float32 or closer) the dot preset.
  others = ('model_flax', 'model_gemm', 'model_f32', 'model_bf16')

  @jax.jit
  def three_steps(rng):  # one program per env (op by op it is ~10x slower)
    start = fused.reset(rng)
    s = {name: start for name in ('model',) + others}
    for t in range(3):
      a = jnp.sin(jnp.arange(fused.action_size) + t)
      s = {name: envs[name].step(s[name], a) for name in s}
    return start.obs, {name: st.obs for name, st in s.items()}

  start, obs = three_steps(jax.random.PRNGKey(0))
  for name in others:
    np.testing.assert_allclose(obs[name], obs['model'], rtol=1e-5, atol=1e-5,
                               err_msg=name)
  assert float(jnp.abs(obs['model'] - start).max()) > 1e-3


def test_train_policy_on_real_mjx_env_same_settings(mods):
  # train_policy on the real MJX env, with the settings ppo_speed's real leg
  # and the data-efficiency baseline use (so its programs come from the
  # cache those filled; this file runs in one process, in this order).
  from zsl_jax import envs
  from zsl_jax.policy.train import train_policy
  config = mods['data_efficiency'].baseline_ppo_config('hopper', 0, True, None)
  artifact, history = train_policy(envs.make('hopper', 'walk'), config)
  assert artifact.meta['trained_in'] == 'mjx'
  assert artifact.meta['num_timesteps'] == config.num_timesteps
  assert [h['step'] for h in history][0] == 0 and len(history) == 3
  assert all(np.isfinite(h['eval/episode_reward']) for h in history)


def test_data_efficiency_model_and_resume(mods, out_dir, capsys):
  de = mods['data_efficiency']
  # --fit-epochs caps the fit (the tiny preset's own cap is 2 epochs).
  argv = ['--tiny', '--seed', '0', '--out-dir', str(out_dir),
          '--fit-epochs', '1']
  result = de.main(argv)
  path = out_dir / 'model_hopper_walk_n2000_s0.json'
  assert path.exists() and result['path'] == str(path)
  written = json.loads(path.read_text())
  assert written['kind'] == 'model' and written['tuples'] == 2000
  assert written['device'] == 'cpu' and written['backend'] == 'cpu'
  assert written['real_tuples'] == written['train_tuples'] + \
      written['val_tuples'] >= 2000
  assert _finite(written['mjx_return'], written['random_return'],
                 written['model_predicted_return'], written['fit_s'])
  assert written['model_steps'] > 0
  assert written['fit_epochs'] == written['fit_config']['max_epochs'] == 1
  # Progress on stderr while it runs; its scratch work is gone once written.
  err = capsys.readouterr().err
  assert 'fit epoch 0: loss ' in err and 'val_seq' in err
  assert 'PPO in the model, step' in err
  assert not (out_dir / 'work').exists()
  # The same configuration again: the existing file is kept.
  mtime = path.stat().st_mtime_ns
  again = de.main(argv)
  assert again['skipped'] and path.stat().st_mtime_ns == mtime
  assert 'skipped' in capsys.readouterr().err


def test_data_efficiency_fit_resumes(mods, tmp_path):
  # A cut-off model run: the same call reloads its data and resumes its fit.
  de = mods['data_efficiency']
  work = tmp_path / 'work'
  _, first, _ = de.fit_model('hopper', 2000, 0, True, fit_epochs=1,
                          work_dir=str(work))
  assert (work / 'data.npz').exists() and first['fit_resumed_from'] is None
  _, again, _ = de.fit_model('hopper', 2000, 0, True, fit_epochs=2,
                          work_dir=str(work))
  assert again['fit_resumed_from'] == 1 and again['fit_epochs'] == 2
  assert again['collect_s'] == first['collect_s']  # loaded, not collected
  assert again['real_tuples'] == first['real_tuples']


def test_data_efficiency_baseline(mods, out_dir, capsys, monkeypatch):
  de = mods['data_efficiency']
  argv = ['--tiny', '--baseline', '--out-dir', str(out_dir)]
  assert de.parse(argv).early_steps == 0  # --tiny: no early run unless asked
  assert de.parse(argv[1:]).early_steps == de.EARLY_STEPS

  def cut_off(*args, **kwargs):  # the call's time limit, in the early run
    raise KeyboardInterrupt
  with monkeypatch.context() as m:
    m.setattr(de, 'add_early_curve', cut_off)
    with pytest.raises(KeyboardInterrupt):
      de.main(argv + ['--early-steps', '160'])
  # The long run was written before the early run began.
  path = out_dir / 'baseline_hopper_walk_s0.json'
  written = json.loads(path.read_text())
  c = written['curve']
  assert written['kind'] == 'baseline' and written['real_steps'] >= 480
  assert len(c['steps']) == len(c['return']) >= 3 and c['steps'][0] == 0
  assert all(_finite(r) for r in c['return'])
  assert 'early_curve' not in written
  # Each evaluation of a baseline run is a line on stderr as it goes.
  assert 'PPO on MJX (baseline), step 0: return ' in capsys.readouterr().err
  # Again with the early run: only it runs; the long run's record stays.
  result = de.main(argv + ['--early-steps', '160'])
  err = capsys.readouterr().err
  assert 'adding it' in err and 'PPO on MJX (early run), step 160: ' in err
  assert 'PPO on MJX (baseline)' not in err
  again = json.loads(path.read_text())
  # What main returns is what it wrote.
  assert result['real_steps'] == written['real_steps']
  assert result['early_curve'] == again['early_curve']
  assert again['curve'] == c and again['wall_s'] == written['wall_s']
  # A full-size command refuses the tiny file rather than skip its own run.
  with pytest.raises(SystemExit, match='holds a --tiny result'):
    de.main(['--baseline', '--out-dir', str(out_dir)])
  # The short run: evaluated after each of its two 80-step updates.
  written = again
  e = written['early_curve']
  assert e['steps'] == [0, 80, 160] and all(_finite(r) for r in e['return'])
  assert written['early_ppo_config']['num_timesteps'] == 160


def test_data_efficiency_variant(mods, out_dir):
  # The MOPO-style setting, the paper's way: an ensemble, a penalty on its
  # disagreement, starts from the dataset and short model episodes; the MJX
  # check keeps the baseline's episode length.
  de = mods['data_efficiency']
  result = de.main(['--tiny', '--seed', '0', '--out-dir', str(out_dir),
                    '--fit-epochs', '1', '--members', '2',
                    '--disagreement-penalty', '1', '--dataset-starts', '1.0',
                    '--ppo', 'episode_length=10'])
  path = out_dir / 'model_hopper_walk_n2000_s0_k2_penalty1_starts1_ep10.json'
  assert result['path'] == str(path)
  w = json.loads(path.read_text())
  assert w['variant'] == 'k2_penalty1_starts1_ep10' and w['members'] == 2
  assert w['model_env_options'] == {'disagreement_penalty': 1.0,
                                    'dataset_starts': 1.0}
  assert w['ppo_overrides'] == ['episode_length=10']
  assert w['ppo_config']['episode_length'] == 10
  assert w['eval_episode_length'] == de.TINY['episode_length'] == 20
  assert len(w['best_val_members']) == 2 and _finite(w['best_val'])
  assert _finite(w['mjx_return'], w['model_predicted_return'])
  # The paper's run of the same size and seed is another file.
  assert path.name != 'model_hopper_walk_n2000_s0.json'


def test_data_efficiency_variant_flags(mods):
  de = mods['data_efficiency']
  v = de.parse(['--members', '5', '--disagreement-penalty', '10',
                '--dataset-starts', '1.0', '--ppo', 'episode_length=20',
                '--tuples', '100000']).variant
  assert v.label == 'k5_penalty10_starts1_ep20' and v.members == 5
  assert de.parse([]).variant == de.Variant()  # the paper's method
  assert de.parse(['--members', '3', '--label', 'mine']).variant.label == 'mine'
  assert de.variant_label(1, {'member': 'step', 'fall_margin': (0.1, 0.3)},
                          ['num_envs=64']) == 'member-step_margin0.1-0.3_num_envs64'
  for bad in (['--disagreement-penalty', '1'],   # needs an ensemble
              ['--members', '0'], ['--ppo', 'nope=1'],
              ['--members', '2', '--label', 'a/b'],
              ['--members', '2', '--label', ''],  # the paper's file name
              ['--baseline', '--members', '2']):
    with pytest.raises(SystemExit):
      de.parse(bad)
  with pytest.raises(SystemExit):  # a variant is for the pipeline only
    mods['ppo_speed'].parse(['--tiny', '--members', '2'])
  # ... but --ppo changes every env's PPO in the speed mode (the issue's own
  # settings), except what that mode sets from its own flags.
  ps = mods['ppo_speed']
  args = ps.parse(['--robot', 'hopper', '--rounds', '16', '--ppo',
                   'num_minibatches=32', '--ppo', 'unroll_length=5'])
  c = ps.speed_config('hopper', 4096, args)
  assert (c.num_envs, c.batch_size, c.num_minibatches, c.unroll_length,
          c.num_updates_per_batch) == (4096, 2048, 32, 5, 4)
  assert ps.speed_config('hopper', 4096, ps.parse([])).batch_size == 512
  for taken in ('num_envs=8', 'batch_size=64', 'num_timesteps=10'):
    with pytest.raises(SystemExit):
      ps.parse(['--ppo', taken])
  assert mods['ppo_speed'].parse(['--tiny', '--pipeline', '--members', '2']
                                 ).variant.label == 'k2'


def _ant_dataset(frame: str):
  """Random states of ant's sensor layout in ``frame`` (no MJX step)."""
  from zsl_jax import data, envs
  spec = envs.sensor_spec('ant', frame)
  e, t, a = 2, 10, 8
  rng = np.random.default_rng(0)
  dones = np.zeros((e, t), bool)
  return data.Dataset(
      obs=rng.normal(size=(e, t, spec.size)).astype(np.float32),
      actions=rng.uniform(-1, 1, (e, t, a)).astype(np.float32),
      next_obs=rng.normal(size=(e, t, spec.size)).astype(np.float32),
      dones=dones, terminated=dones.copy(),
      meta={'robot': 'ant', 'sensor_names': list(spec.names),
            'action_size': a})


class _Stop(Exception):
  pass


def test_data_efficiency_heading_frame(mods, tmp_path, monkeypatch):
  # The frame reaches the baseline's env and the model run's collect, the
  # files carry it, and a planar robot is refused. (PPO and the fit are
  # stubbed: their frame comes from the data, tested in test_policy.)
  de = mods['data_efficiency']
  assert de.parse([]).velocity_frame == 'world'
  args = de.parse(['--robot', 'ant', '--velocity-frame', 'heading'])
  assert args.velocity_frame == 'heading'
  with pytest.raises(SystemExit):
    de.parse(['--robot', 'hopper', '--velocity-frame', 'heading'])
  assert os.path.basename(de.out_path('d', 'model', 'ant', 'walk', 1, 1000,
                                      'k5', 'heading')) == \
      'model_ant_walk_heading_n1000_s1_k5.json'
  assert os.path.basename(de.out_path('d', 'baseline', 'ant', 'walk', 1)) == \
      'baseline_ant_walk_s1.json'  # the world frame's names are unchanged
  envs_seen = []

  def fake_train(env, config, target, progress_fn=None):
    envs_seen.append(env)
    return [{'step': 0, 'eval/episode_reward': 1.0, 'wall_s': 0.5}], False, 0.5
  monkeypatch.setattr(de, 'train_until', fake_train)
  res = de.main(['--tiny', '--baseline', '--robot', 'ant', '--velocity-frame',
                 'heading', '--out-dir', str(tmp_path)])
  path = tmp_path / 'baseline_ant_walk_heading_s0.json'
  assert res['path'] == str(path)
  assert json.loads(path.read_text())['velocity_frame'] == 'heading'
  assert envs_seen[-1].robot.velocity_frame == 'heading'
  assert 'vel_fwd' in envs_seen[-1].spec.names
  # The early run added later builds its env in the file's frame.
  de.add_early_curve(json.loads(path.read_text()), 160)
  assert envs_seen[-1].robot.velocity_frame == 'heading'
  # The model run collects in the frame asked ...
  from zsl_jax import data as data_lib
  asked = {}

  def fake_collect(robot, num_steps, **kwargs):
    asked.update(kwargs, robot=robot)
    raise _Stop
  monkeypatch.setattr(data_lib, 'collect', fake_collect)
  with pytest.raises(_Stop):
    de.main(['--tiny', '--robot', 'ant', '--velocity-frame', 'heading',
             '--out-dir', str(tmp_path)])
  assert asked['robot'] == 'ant' and asked['velocity_frame'] == 'heading'
  # ... and a work folder of the other frame's data is refused, not fitted.
  work = tmp_path / 'work'
  _ant_dataset('world').save(str(work / 'data.npz'))
  with pytest.raises(ValueError, match='world-frame data, not heading'):
    de.fit_model('ant', 2000, 0, True, work_dir=str(work),
                 velocity_frame='heading')
  # ppo_speed's pipeline: the real PPO and the model run in the same frame.
  ps = mods['ppo_speed']
  with pytest.raises(SystemExit):
    ps.parse(['--tiny', '--pipeline', '--velocity-frame', 'heading'])  # hopper
  frames = {}

  def fake_model_run(*a, velocity_frame='world', **k):
    frames['model'] = velocity_frame
    return {'mjx_return': 1.0, 'model_steps': 10, 'real_tuples': 100,
            'collect_s': 1.0, 'fit_s': 1.0, 'ppo_s': 1.0, 'eval_s': 1.0,
            'model_predicted_return': 2.0, 'model_curve': {}, 'ppo_config': {}}
  monkeypatch.setattr(ps.de, 'run_model_config', fake_model_run)
  monkeypatch.setattr(ps.de, 'train_until', fake_train)
  out = ps.main(['--tiny', '--pipeline', '--robot', 'ant', '--velocity-frame',
                 'heading'])
  assert frames['model'] == 'heading' and out['velocity_frame'] == 'heading'
  assert envs_seen[-1].robot.velocity_frame == 'heading'


def test_summarize_on_the_runs(mods, out_dir, tmp_path):
  # It reads what the data_efficiency tests above wrote (their runs are too
  # slow to repeat here); selected alone (-k) it has nothing to read.
  if not (list(out_dir.glob('baseline_*.json')) and list(
      out_dir.glob('model_*.json'))):
    pytest.skip('needs the data_efficiency tests of this module first')
  res = mods['summarize'].main([str(out_dir), '--plot',
                                str(tmp_path / 'p.png'),
                                '--out', str(tmp_path / 't.md')])
  models = sorted(p.name for p in out_dir.glob('model_*.json'))
  assert res['num_models'] == len(models) and res['num_baselines'] == 1
  assert all(_finite(r['factor']) and r['factor'] >= 0 for r in res['rows'])
  assert (tmp_path / 'p.png').stat().st_size > 1000
  text = (tmp_path / 't.md').read_text()
  if len(models) == 1:  # the variant's test did not run
    assert '| hopper | 2,000 |' in text
  else:  # a row per variant, the paper's method first
    assert text.index('| hopper | self-model | 2,000 |') < text.index(
        '| hopper | k2_penalty1_starts1_ep10 | 2,000 |')
  # Where each run of the baseline ran (the early one was added later).
  assert ('- baseline hopper/walk seed 0: long run on cpu, early run on cpu'
          in text)
  assert '- model-trained hopper/walk on cpu: 2,000 tuples seed 0' in text


def _model(robot, tuples, seed, ret, real):
  return {'kind': 'model', 'robot': robot, 'task': 'walk', 'tuples': tuples,
          'seed': seed, 'mjx_return': ret, 'real_tuples': real}


def test_summarize_known_answer(mods, tmp_path):
  s = mods['summarize']
  base = {'kind': 'baseline', 'robot': 'ant', 'task': 'walk', 'seed': 0,
          'curve': {'steps': [0, 1000, 2000, 3000],
                    'return': [0.0, 10.0, 5.0, 30.0]}}
  (tmp_path / 'b.json').write_text(json.dumps(base))
  # Running max [0, 10, 10, 30]: 15 is reached a quarter of the way from
  # 2,000 to 3,000 steps.
  runs = [_model('ant', 1000, 0, 15.0, 100),   # 2,250 steps
          _model('ant', 1000, 1, 5.0, 100),    # 500 steps
          _model('ant', 1000, 2, 10.0, 100),   # 1,000 steps
          _model('ant', 10000, 0, 99.0, 1000)]  # never: > 3,000 steps
  for i, r in enumerate(runs):
    (tmp_path / f'm{i}.json').write_text(json.dumps(r))
  (tmp_path / 'other.json').write_text('[1, 2]')  # not ours: ignored
  res = s.main([str(tmp_path)])
  got = {(r['tuples'], r['seed']): r for r in res['rows']}
  assert got[(1000, 0)]['factor'] == pytest.approx(22.5)
  assert got[(1000, 1)]['factor'] == pytest.approx(5.0)
  assert got[(1000, 2)]['factor'] == pytest.approx(10.0)
  assert got[(10000, 0)]['reached'] is False
  assert got[(10000, 0)]['factor'] == pytest.approx(3.0)
  cells = {c['tuples']: c for c in res['cells']}
  assert cells[1000]['factor_mean'] == pytest.approx(12.5)
  assert cells[1000]['paper'] == 212.0 and cells[1000]['seeds'] == 3
  assert cells[10000]['lower_bound']
  # Spread over seeds: mean ± std (min to max); one seed: its value alone.
  assert ('| ant | 1,000 | 3 | 10 ± 4.1 (5 to 15) | 12.5 ± 7.4 (5 to 22.5) '
          '| 212.0 |') in res['table']
  assert '| ant | 10,000 | 1 (<3 seeds) | 99 | >3 | 21.5 |' in res['table']


def test_summarize_keeps_frames_apart(mods, tmp_path):
  # A heading-frame run is measured against the heading baseline only (the
  # walk rewards another velocity), in rows and a panel of its own.
  s = mods['summarize']
  curve = {'steps': [0, 1000, 2000], 'return': [0.0, 10.0, 20.0]}
  world = {'kind': 'baseline', 'robot': 'ant', 'task': 'walk', 'seed': 0,
           'curve': curve}  # written before the option: the world frame
  heading = dict(world, velocity_frame='heading',
                 curve={'steps': [0, 1000, 2000], 'return': [0.0, 2.0, 4.0]})
  runs = {'b0': world, 'b1': heading,
          'm0': _model('ant', 1000, 0, 10.0, 100),  # world: 1,000 steps
          'm1': dict(_model('ant', 1000, 0, 3.0, 100),
                     velocity_frame='heading'),  # heading: 1,500 steps
          'm2': dict(_model('humanoid', 1000, 0, 3.0, 100),
                     velocity_frame='heading')}  # no baseline of its frame
  runs['m3'] = dict(runs['m2'], velocity_frame='world', mjx_return=1.0)
  runs['b2'] = dict(world, robot='humanoid')
  for name, r in runs.items():
    (tmp_path / f'{name}.json').write_text(json.dumps(r))
  res = s.main([str(tmp_path), '--plot', str(tmp_path / 'p.png')])
  got = {(r['robot'], r['velocity_frame']): r for r in res['rows']}
  assert got[('ant', 'world')]['factor'] == pytest.approx(10.0)
  assert got[('ant', 'heading')]['factor'] == pytest.approx(15.0)
  assert got[('humanoid', 'heading')]['factor'] is None
  assert got[('humanoid', 'world')]['factor'] == pytest.approx(1.0)
  lines = res['table'].splitlines()
  rows = [l for l in lines if l.startswith('| ant') or l.startswith('| hum')]
  assert [r.split(' | ')[0] for r in rows] == [
      '| ant', '| ant (heading)', '| humanoid', '| humanoid (heading)']
  assert rows[1] == '| ant (heading) | 1,000 | 1 (<3 seeds) | 3 | 15 | 212.0 |'
  assert 'n/a (no baseline)' in rows[3]
  base = [l for l in lines if l.startswith('- baseline ant')]
  assert base == ['- baseline ant/walk seed 0: long run on ?',
                  '- baseline ant (heading)/walk seed 0: long run on ?']
  assert '- model-trained ant (heading)/walk on ?: 1,000 tuples seed 0' in lines
  assert (tmp_path / 'p.png').stat().st_size > 1000


def test_provenance_names_each_device(mods):
  runs = [dict(_model('ant', 10000, 1, 0.0, 1), device='H100'),
          dict(_model('ant', 1000, 2, 0.0, 1), device='cpu'),
          dict(_model('ant', 1000, 0, 0.0, 1), device='H100')]
  base = {'robot': 'ant', 'task': 'walk', 'seed': 3, 'device': 'cpu',
          'curve': {}}  # no early run: none named
  assert mods['summarize'].provenance(runs, [base]).splitlines() == [
      '- baseline ant/walk seed 3: long run on cpu',
      '- model-trained ant/walk on H100: 1,000 tuples seed 0, '
      '10,000 tuples seed 1',
      '- model-trained ant/walk on cpu: 1,000 tuples seed 2']


def test_summarize_reads_the_early_curve(mods, tmp_path):
  s = mods['summarize']
  base = {'kind': 'baseline', 'robot': 'hopper', 'task': 'walk', 'seed': 0,
          'curve': {'steps': [0, 1000, 2000, 3000],
                    'return': [0.0, 10.0, 5.0, 30.0]},
          'early_curve': {'steps': [0, 250, 500], 'return': [0.0, 12.0, 16.0]}}
  (tmp_path / 'b.json').write_text(json.dumps(base))
  # Merged: 0, 250, 500 from the short run, then 1,000.. from the long one;
  # running max [0, 12, 16, 16, 16, 30]: 15 is met 3/4 of the way to 500.
  (tmp_path / 'm.json').write_text(json.dumps(_model('hopper', 1000, 0, 15.0,
                                                     100)))
  res = s.main([str(tmp_path), '--plot', str(tmp_path / 'p.png')])
  (row,) = res['rows']
  assert row['baseline_steps'] == pytest.approx(437.5)
  assert row['factor'] == pytest.approx(4.375) and row['reached']
  steps, rets = s.baseline_curve(base)
  assert steps.tolist() == [0, 250, 500, 1000, 2000, 3000]
  assert rets.tolist() == [0, 12, 16, 10, 5, 30]


@pytest.mark.skipif(not os.environ.get('ZSL_SLOW_TESTS'),
                    reason='~1.5 min more on 2 CPU cores: collect, fit and '
                    'both PPO runs again; set ZSL_SLOW_TESTS=1')
def test_ppo_speed_pipeline_tiny(mods, tmp_path):
  # In a variant (as the MOPO-style setting): real PPO keeps the robot's
  # settings, the model's PPO its overrides.
  result = mods['ppo_speed'].main(['--tiny', '--pipeline', '--members', '2',
                                   '--disagreement-penalty', '1',
                                   '--ppo', 'episode_length=10',
                                   '--out', str(tmp_path / 'pipe.json')])
  m, q = result['pipeline']['model_pipeline'], result['pipeline']['real_ppo']
  assert m['variant']['variant'] == 'k2_penalty1_ep10'
  assert result['pipeline']['ppo_config']['episode_length'] == 10
  assert q['ppo_config']['episode_length'] == 20
  assert m['real_steps'] >= 2000 and q['real_steps'] >= 0
  assert _finite(m['wall_s'], m['mjx_return'], q['wall_s'])
  assert isinstance(q['reached'], bool)
  assert isinstance(q['untrained_reaches_target'], bool)
  assert q['real_steps'] <= q['max_real_steps']


def test_ppo_speed_pipeline_flags_an_untrained_win(mods):
  # The race's real PPO stops after step 0; its step-0 return still says
  # whether the model's policy beat no training at all.
  rows = [{'step': 0, 'eval/episode_reward': 25.5},
          {'step': 266240, 'eval/episode_reward': 26.6}]
  u = mods['ppo_speed'].untrained
  assert u(rows, 0.71) == {'untrained_return': 25.5,
                           'untrained_reaches_target': True}
  assert u(rows, 368.5)['untrained_reaches_target'] is False
  assert u(rows[1:], 0.71) == {'untrained_return': None,
                               'untrained_reaches_target': False}
  assert u([{'step': 0, 'eval/episode_reward': float('nan')}], 0.0) == {
      'untrained_return': None, 'untrained_reaches_target': False}


def test_sensor_screen_adds_imu_columns(tmp_path):
  """benchmarks/sensor_screen.py: the patched layout (its own process)
  records gyro rates and a unit heading vector beside the paper's columns,
  the fit reads the variant's columns (monitored on the paper's, the base
  weighted), and the summary tables it."""
  import subprocess
  work = tmp_path / 'screen'
  subprocess.run([sys.executable, str(BENCH / 'sensor_screen.py'), '--tiny',
                  '--variant', 'gyro_yaw', '--work-dir', str(work),
                  '--monitor', 'paper', '--base-weight', '3',
                  '--weight-decay', '0.5'],
                 check=True, capture_output=True, text=True)
  screen = _load('sensor_screen')
  (path,) = work.glob('screen_*_tiny.json')
  r = json.loads(path.read_text())
  from zsl_jax import envs
  paper = list(envs.sensor_spec('ant').names)
  assert r['sensors'] == paper + list(screen.EXTRA)
  assert r['train_tuples'] == 20 * 60
  base = [n for n in paper if not n.startswith(('qpos:', 'qvel:'))]
  assert r['fit_config']['monitor_columns'] == paper
  assert r['fit_config']['column_weights'] == [[n, 3.0] for n in base]
  assert len(base) == 6 and r['fit']['monitor'] == 'seq'
  assert set(r['scores']) == {'model', 'linear', 'stays'}
  assert all(math.isfinite(v) for v in
             r['scores']['model']['paper_columns'].values())
  (data,) = work.glob('data_*.npz')
  with np.load(data) as z:
    obs = z['obs']
  d = len(paper)
  # The heading is a unit vector; the rates move under random actions.
  np.testing.assert_allclose(obs[..., d + 3] ** 2 + obs[..., d + 4] ** 2, 1,
                             atol=1e-5)
  assert obs[..., d:d + 3].std(axis=(0, 1)).min() > 0.05
  text = screen.summary([str(work)])
  assert r['fit_config']['weight_decay'] == 0.5
  label = ('gyro_yaw (monitor: paper columns) (base weight 3) (weight decay '
           '0.5)')
  assert f'| ant | {label} | 1,200 | 10 | 1 |' in text
  assert f'| ant | {label}: stays |' in text
  # A heading-frame record tables its forward velocity, vel_fwd.
  h = json.loads(json.dumps(r).replace('"vel_x"', '"vel_fwd"'))
  h['velocity_frame'] = 'heading'
  fwd = h['scores']['model']['base']['1']['vel_fwd']
  text = screen.table([h])
  assert f'| ant | {label} (heading frame) | 1,200 |' in text
  assert f'{fwd:.3f}' in text.splitlines()[2].split('|')[8]
  # Patching after an env is built would leave that env's layout stale.
  envs.make('hopper')
  with pytest.raises(RuntimeError, match='before the sensors'):
    screen.install_extra_sensors('ant')
