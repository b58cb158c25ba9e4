"""Tests of the self-model (zsl_jax.selfmodel): CPU, tiny sizes.

Fitted models are shared through module-scoped fixtures; all data is a
synthetic stable linear system s' = M s + B a laid out as hopper data (real
hopper sensor names, D=10, A=3), with episode ends so masking is exercised.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import pathlib
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from zsl_jax import data as data_lib
from zsl_jax import envs
from zsl_jax.selfmodel import (FitConfig, Normalizer, SelfModel,
                               SelfModelConfig, fit, fit_outcome)
from zsl_jax.selfmodel import checkpoints, losses
from zsl_jax.selfmodel.training import all_starts

NAMES = envs.sensor_spec('hopper').names
D, A = len(NAMES), 3
SMALL = SelfModelConfig(hidden_size=32, decoder_layers=(32,))
FIT = FitConfig(seq_len=50, batch_size=32, windows_per_epoch=32 * 20,
                max_epochs=60, patience=60, learning_rate=3e-3,
                val_windows=256, val_batch_size=128)


def linear_dataset(num_envs=24, steps=80, seed=0, episode=(40, 120),
                   robot='hopper', names=NAMES, scale=None):
  """Rows of a stable linear system with random episode lengths."""
  rng = np.random.default_rng(seed)
  sysrng = np.random.default_rng(123)  # the same system for every seed
  d = len(names)
  m = sysrng.normal(size=(d, d))
  m = 0.9 * m / np.abs(np.linalg.eigvals(m)).max()
  b = sysrng.normal(size=(d, A)) * 0.5
  scale = np.ones(d) if scale is None else scale
  obs, acts, nxt, dones = [], [], [], []
  s = rng.normal(size=(num_envs, d))
  left = rng.integers(*episode, size=num_envs)
  for _ in range(steps):
    a = rng.uniform(-1, 1, size=(num_envs, A))
    s1 = s @ m.T + a @ b.T
    left = left - 1
    done = left <= 0
    obs.append(s), acts.append(a), nxt.append(s1), dones.append(done)
    s = np.where(done[:, None], rng.normal(size=(num_envs, d)), s1)
    left = np.where(done, rng.integers(*episode, size=num_envs), left)
  f = lambda x: (np.stack(x, 1) * (scale if x is not acts else 1)).astype(
      np.float32)
  dones = np.stack(dones, 1)
  return data_lib.Dataset(
      obs=f(obs), actions=np.stack(acts, 1).astype(np.float32),
      next_obs=f(nxt), dones=dones, terminated=dones.copy(),
      meta={'robot': robot, 'sensor_names': list(names), 'action_size': A,
            'seed': seed})


@pytest.fixture(scope='module')
def dataset():
  # Unequal scales per dim: the normaliser must even them out.
  return linear_dataset(scale=np.linspace(0.1, 10.0, D))


@pytest.fixture(scope='module')
def split(dataset):
  return dataset.split(num_val_envs=4)


@pytest.fixture(scope='module')
def fitted(split):
  train, val = split
  return fit(train, val, SMALL, FIT)


@pytest.fixture(scope='module')
def model(split):
  train, _ = split
  config = SMALL.for_data('hopper', NAMES, D, A)
  norm = Normalizer.fit(train.obs, train.next_obs)
  return SelfModel.create(config, jax.random.PRNGKey(1), norm)


# -- the model ----------------------------------------------------------------
def test_shapes_and_dtypes(model):
  h = model.init_hidden(batch_shape=())
  h = model.observe(h, jnp.ones((D,)))
  h, s = model.predict(h, jnp.zeros((A,)))
  assert s.shape == (D,) and s.dtype == jnp.float32
  h = model.init_hidden(batch_shape=(5, 2))
  assert all(x.shape[:2] == (5, 2) for x in jax.tree_util.tree_leaves(h))
  h = model.observe(h, jnp.ones((5, 2, D)))
  h, s = model.predict(h, jnp.zeros((5, 2, A)))
  assert s.shape == (5, 2, D) and s.dtype == jnp.float32
  states = model.imagine(jnp.ones((4, D)), jnp.zeros((4, 7, A)))
  assert states.shape == (4, 7, D) and states.dtype == jnp.float32
  assert model.config.state_size == D and model.config.action_size == A
  assert model.config.robot == 'hopper'
  assert model.config.sensor_names == NAMES


def test_imagine_equals_predict_loop(model, split):
  train, _ = split
  s0 = jnp.asarray(train.obs[:6, 0])
  acts = jnp.asarray(train.actions[:6, :12])
  states = model.imagine(s0, acts)
  h = model.observe(model.init_hidden((6,)), s0)
  loop = []
  for t in range(12):
    h, s = model.predict(h, acts[:, t])
    loop.append(s)
  np.testing.assert_allclose(states, jnp.stack(loop, 1), rtol=1e-5,
                             atol=1e-5)
  # Not a constant map: the actions matter.
  other = model.imagine(s0, -acts)
  assert float(jnp.abs(other - states).max()) > 1e-4


def test_fused_gru_is_flax_gru():
  """The fused cell: flax's GRUCell's parameters, initial weights and
  function, with the gates in two matmuls."""
  import flax.linen as nn
  from zsl_jax.selfmodel.networks import GRUCell
  h = jax.random.normal(jax.random.PRNGKey(1), (5, 16))
  x = jax.random.normal(jax.random.PRNGKey(2), (5, 3))
  ours = GRUCell(features=16).init(jax.random.PRNGKey(0), h, x)
  theirs = nn.GRUCell(features=16).init(jax.random.PRNGKey(0), h, x)
  assert (jax.tree_util.tree_structure(ours)
          == jax.tree_util.tree_structure(theirs))
  jax.tree.map(np.testing.assert_array_equal, ours, theirs)
  # Random biases too (they init at zero), so that a gate's bias in the
  # wrong place shows.
  leaves, tree = jax.tree_util.tree_flatten(theirs)
  keys = jax.random.split(jax.random.PRNGKey(3), len(leaves))
  params = jax.tree_util.tree_unflatten(tree, [
      leaf + 0.5 * jax.random.normal(k, leaf.shape)
      for leaf, k in zip(leaves, keys)])
  got, _ = GRUCell(features=16).apply(params, h, x)
  want, _ = nn.GRUCell(features=16).apply(params, h, x)
  np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)
  assert float(jnp.abs(got - h).max()) > 0.1  # not the identity
  # The elementwise input projection: the same function, with no GEMM of
  # the 3 input features left; inputs above its size keep the GEMM.
  ew = GRUCell(features=16, elementwise_inputs=3)
  got_ew, _ = ew.apply(params, h, x)
  np.testing.assert_allclose(got_ew, want, rtol=1e-5, atol=1e-6)
  # Its derivatives too (a custom JVP: the product's own), w.r.t. params
  # and input, in reverse mode and in forward mode; the gradient's
  # projection terms are GEMMs, not one reduction per input.
  loss = lambda cell: lambda p, i: jnp.sum(jnp.sin(cell.apply(p, h, i)[0]))
  gemm = GRUCell(features=16)
  for how in (jax.grad, jax.jacfwd):
    for a, b in zip(how(loss(ew), (0, 1))(params, x),
                    how(loss(gemm), (0, 1))(params, x)):
      jax.tree.map(lambda u, v: np.testing.assert_allclose(
          u, v, rtol=1e-5, atol=1e-5), a, b)
  from zsl_jax.selfmodel.networks import small_input_projection
  w = jax.random.normal(jax.random.PRNGKey(5), (3, 8))
  grad_text = str(jax.make_jaxpr(jax.grad(
      lambda x_, w_: jnp.sum(small_input_projection(x_, w_) ** 2),
      (0, 1)))(x, w))
  assert grad_text.count('dot_general[') == 2
  dots = lambda cell, p, inputs: str(jax.make_jaxpr(
      lambda c, i: cell.apply(p, c, i))(h, inputs)).count('dot_general[')
  assert dots(ew, params, x) == 1
  assert dots(GRUCell(features=16), params, x) == 2
  wide = jax.random.normal(jax.random.PRNGKey(4), (5, 4))
  wide_params = GRUCell(features=16).init(jax.random.PRNGKey(0), h, wide)
  assert dots(ew, wide_params, wide) == 2


def test_jit_and_vmap(model):
  rng = np.random.default_rng(0)
  s0 = jnp.asarray(rng.normal(size=(8, D)), jnp.float32)
  acts = jnp.asarray(rng.uniform(-1, 1, size=(8, 5, A)), jnp.float32)
  eager = model.imagine(s0, acts)
  jitted = jax.jit(lambda m, s, a: m.imagine(s, a))(model, s0, acts)
  closed = jax.jit(lambda s, a: model.imagine(s, a))(s0, acts)
  np.testing.assert_allclose(jitted, eager, rtol=1e-5, atol=1e-5)
  np.testing.assert_allclose(closed, eager, rtol=1e-5, atol=1e-5)
  # vmap over single windows equals the batched call.
  one = jax.vmap(lambda s, a: model.imagine(s[None], a[None])[0])(s0, acts)
  np.testing.assert_allclose(one, eager, rtol=1e-5, atol=1e-5)

  @jax.jit
  def step(h, s, a):
    return model.predict(model.observe(h, s), a)

  h, s = jax.vmap(step)(model.init_hidden((8,)), s0, acts[:, 0])
  np.testing.assert_allclose(s, eager[:, 0], rtol=1e-5, atol=1e-5)
  assert h['gru'].shape == (8, SMALL.hidden_size)


def test_rollout(model):
  s0 = jnp.zeros((3, D))
  policy = lambda obs, key: jax.random.uniform(key, (obs.shape[0], A),
                                               minval=-1, maxval=1)
  states, actions = jax.jit(model.rollout, static_argnums=(0, 2))(
      policy, s0, 9, jax.random.PRNGKey(0))
  assert states.shape == (3, 9, D) and actions.shape == (3, 9, A)
  np.testing.assert_allclose(model.imagine(s0, actions), states, rtol=1e-5,
                             atol=1e-5)


def test_loss_masks_steps_after_episode_end(model, split):
  train, _ = split
  starts = jnp.asarray(all_starts(train, 10)[:64])
  s0, acts, tg = data_lib.gather_windows(train.obs, train.actions,
                                         train.next_obs, starts, 10)
  full = jnp.ones((64, 10), bool)
  batch = losses.normalize_batch(model.normalizer, s0, acts, tg, full)
  loss, metrics = losses.selfmodel_loss(model.params, batch,
                                        config=model.config,
                                        normalizer=model.normalizer)
  assert set(metrics) >= {'loss', 'recon', 'single', 'seq'}
  np.testing.assert_allclose(
      loss, (metrics['recon'] + metrics['single'] + metrics['seq']) / 3,
      rtol=1e-6)
  # Garbage beyond the mask changes nothing.
  mask = full.at[:, 5:].set(False)
  junk = tg.at[:, 5:].set(1e6)
  a = losses.selfmodel_loss(
      model.params, losses.normalize_batch(model.normalizer, s0, acts, tg,
                                           mask),
      config=model.config, normalizer=model.normalizer)[0]
  b = losses.selfmodel_loss(
      model.params, losses.normalize_batch(model.normalizer, s0, acts, junk,
                                           mask),
      config=model.config, normalizer=model.normalizer)[0]
  np.testing.assert_allclose(a, b, rtol=1e-6)
  assert abs(float(a) - float(loss)) > 1e-6


# -- fitting ------------------------------------------------------------------
def test_losses_decrease(fitted):
  _, history = fitted
  for k in ('train_loss', 'train_seq', 'val_seq'):
    assert history[k][-1] < 0.5 * history[k][0], (k, history[k])
  assert history['best_epoch'] >= 0 and np.isfinite(history['best_val'])


def test_learns_linear_system(fitted, split):
  model, _ = fitted
  train, val = split
  report = model.evaluate(val, train=train)
  json.dumps(report, allow_nan=False)  # plain JSON
  assert report['horizons'] == [1, 10, 50]
  assert report['skipped'] == [100] and report['notes']
  for h in ('1', '10', '50'):
    ours, stays = report['model']['mse'][h], report['stays']['mse'][h]
    assert ours < 0.25 * stays, (h, ours, stays)
  assert report['model']['mse']['10'] < 0.1
  # The least-squares baseline is exact on a linear system.
  assert report['linear']['mse']['10'] < 1e-3
  assert set(report['model']['per_dim']['10']) == set(NAMES)
  assert len(report['model']['curve']) == 50


def test_checkpoint_round_trip(fitted, split, tmp_path):
  model, _ = fitted
  _, val = split
  folder = model.save(str(tmp_path / 'm'))
  assert pathlib.Path(folder).is_dir()
  loaded = SelfModel.load(str(tmp_path / 'm'))
  assert loaded.config == model.config
  same = jax.tree_util.tree_map(lambda a, b: bool(np.array_equal(a, b)),
                                (model.params, model.normalizer,
                                 model.linear),
                                (loaded.params, loaded.normalizer,
                                 loaded.linear))
  assert all(jax.tree_util.tree_leaves(same))
  s0 = jnp.asarray(val.obs[:, 0])
  acts = jnp.asarray(val.actions[:, :15])
  np.testing.assert_array_equal(model.imagine(s0, acts),
                                loaded.imagine(s0, acts))


RESUME = dataclasses.replace(FIT, max_epochs=4, patience=10)


class _Interrupt(Exception):
  pass


@pytest.fixture(scope='module')
def resumed(split, tmp_path_factory):
  """(uninterrupted model, history), (resumed model, history), out_dir."""
  train, val = split
  whole = fit(train, val, SMALL, RESUME)
  out = str(tmp_path_factory.mktemp('resume') / 'model')

  def stop_after_two(epoch, metrics):
    if epoch == 1:
      raise _Interrupt

  with pytest.raises(_Interrupt):
    fit(train, val, SMALL, RESUME, out_dir=out, progress_fn=stop_after_two)
  seen = []
  again = fit(train, val, SMALL, RESUME, out_dir=out,
              progress_fn=lambda e, m: seen.append(e))
  assert seen == [2, 3]  # only the epochs left ran
  return whole, again, out


def test_resume_is_bit_exact(resumed):
  (m1, h1), (m2, h2), out = resumed
  assert h2['resumed_from'] == 2 and h1['resumed_from'] is None
  # What reports and summaries record of a fit: plain JSON, the resume kept.
  outcome = fit_outcome(h2)
  assert json.loads(json.dumps(outcome)) == outcome
  assert outcome['resumed_from'] == 2 and outcome['epochs_run'] == 4
  assert fit_outcome(h1)['resumed_from'] is None
  same = jax.tree_util.tree_map(lambda a, b: bool(np.array_equal(a, b)),
                                m1.params, m2.params)
  assert all(jax.tree_util.tree_leaves(same))
  assert h1['val_seq'] == h2['val_seq']
  assert h1['train_loss'] == h2['train_loss']
  # The fit's folder loads as a model.
  m3 = SelfModel.load(out)
  assert all(jax.tree_util.tree_leaves(jax.tree_util.tree_map(
      lambda a, b: bool(np.array_equal(a, b)), m1.params, m3.params)))


def test_resume_refuses_other_data(resumed, split):
  _, _, out = resumed
  train, val = split
  other = linear_dataset(seed=7).split(num_val_envs=4)
  with pytest.raises(ValueError, match='fingerprint'):
    fit(other[0], other[1], SMALL, RESUME, out_dir=out)
  walker = envs.sensor_spec('walker2d').names
  w = linear_dataset(robot='walker2d', names=walker).split(num_val_envs=4)
  with pytest.raises(ValueError, match='robot'):
    fit(w[0], w[1], SMALL, RESUME, out_dir=out)
  with pytest.raises(ValueError, match='fit settings'):
    fit(train, val, SMALL, dataclasses.replace(RESUME, seed=3), out_dir=out)


def test_nan_in_data_is_reported(split):
  train, val = split
  obs = train.obs.copy()
  obs[2, 17, 4] = np.nan
  bad = dataclasses.replace(train, obs=obs)
  with pytest.raises(ValueError, match=r'non-finite.*obs.*env 2, step 17'):
    fit(bad, val, SMALL, RESUME)


def test_rows_shorter_than_seq_len_are_refused(split):
  train, val = split
  with pytest.raises(ValueError, match='seq_len'):
    fit(train, val, SMALL, dataclasses.replace(RESUME, seq_len=500))


def test_divergence_stops_and_keeps_checkpoint(split, tmp_path):
  train, val = split
  out = str(tmp_path / 'div')
  good, _ = fit(train, val, SMALL, dataclasses.replace(RESUME, max_epochs=2),
                out_dir=out)
  # Resume with a learning rate that blows the params up in epoch 2.
  boom = dataclasses.replace(RESUME, learning_rate=1e30, grad_clip=1e30)
  with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter('always')
    model, history = fit(train, val, SMALL, boom, out_dir=out)
  assert history['stop_reason'].startswith('diverged in epoch 2'), history
  assert any('diverged' in str(w.message) for w in caught)
  assert len(history['val_seq']) == 2  # the bad epoch is not recorded
  mngr = checkpoints.manager(out)
  assert mngr.latest_step() == 2
  mngr.close()
  for m in (model, checkpoints.load_training_model(out)):
    assert all(jax.tree_util.tree_leaves(jax.tree_util.tree_map(
        lambda a, b: bool(np.array_equal(a, b)), good.params, m.params)))


# -- CLI and benchmark ----------------------------------------------------------
def test_cli_fit(split, tmp_path, capsys):
  from zsl_jax import cli
  train, _ = split
  path = linear_dataset(num_envs=20, steps=40).save(str(tmp_path / 'd.npz'))
  out = tmp_path / 'run'
  rc = cli.main(['fit', '--data', path, '--out', str(out), '--epochs', '2',
                 '--batch-size', '16', '--seq-len', '20', '--hidden', '16',
                 '--windows-per-epoch', '64', '--no-progress',
                 '--column-weights', 'vel_x=3', '--monitor-columns',
                 'vel_x,z', '--keep', 'last'])
  assert rc == 0
  assert 'the model keeps the last epoch, 1' in capsys.readouterr().out
  report = json.loads((out / 'open_loop_error.json').read_text())
  assert report['fit']['epochs_run'] == 2
  assert report['fit_config']['column_weights'] == [['vel_x', 3.0]]
  assert report['fit_config']['monitor_columns'] == ['vel_x', 'z']
  assert report['fit_config']['keep'] == 'last'
  assert report['fit']['keep'] == 'last'
  assert report['model_config']['hidden_size'] == 16
  assert report['fit_config']['learning_rate'] == FitConfig().learning_rate
  assert (out / 'open_loop_error.png').stat().st_size > 1000
  assert SelfModel.load(str(out)).config.hidden_size == 16
  # --monitor: the metric that picks the epoch, in the record and the
  # printed line.
  rc = cli.main(['fit', '--data', path, '--out', str(tmp_path / 'r4'),
                 '--epochs', '1', '--batch-size', '16', '--seq-len', '20',
                 '--hidden', '16', '--windows-per-epoch', '64',
                 '--no-progress', '--monitor', 'single'])
  assert rc == 0 and '(validation single ' in capsys.readouterr().out
  report = json.loads((tmp_path / 'r4' / 'open_loop_error.json').read_text())
  assert report['fit_config']['monitor'] == 'single'
  assert report['fit']['monitor'] == 'single'
  # A fit that blows up in its first epoch has no epoch to keep: the line
  # says so (it printed "the model keeps the last epoch, -1").
  with warnings.catch_warnings():
    warnings.simplefilter('ignore', RuntimeWarning)
    rc = cli.main(['fit', '--data', path, '--out', str(tmp_path / 'r5'),
                   '--epochs', '2', '--batch-size', '16', '--seq-len', '20',
                   '--hidden', '16', '--windows-per-epoch', '64',
                   '--no-progress', '--lr', '1e30', '--grad-clip', '1e30',
                   '--keep', 'last'])
  line = capsys.readouterr().out
  assert rc == 0 and 'diverged in epoch 0' in line, line
  assert 'no epoch finished: the model holds its initial weights' in line
  assert 'last epoch, -1' not in line
  rc = cli.main(['fit', '--data', path, '--out', str(tmp_path / 'r2'),
                 '--seq-len', '500', '--no-progress'])
  assert rc == 2 and 'seq_len' in capsys.readouterr().err
  rc = cli.main(['fit', '--data', path, '--out', str(tmp_path / 'r3'),
                 '--seq-len', '20', '--column-weights', 'gyro_x=2',
                 '--no-progress'])
  assert rc == 2 and 'not a sensor' in capsys.readouterr().err


@pytest.mark.parametrize('extra', [[], ['--members', '2', '--verbose']])
def test_benchmark_smoke(tmp_path, extra):
  path = pathlib.Path(__file__).resolve().parents[1] / 'benchmarks' / 'fit.py'
  spec = importlib.util.spec_from_file_location('bench_fit', path)
  bench = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(bench)
  data_path = linear_dataset(num_envs=20, steps=40).save(
      str(tmp_path / 'd.npz'))
  out = tmp_path / 'bench.json'
  result = bench.main(['--tiny', '--data', data_path, '--hidden', '16',
                       '--out', str(out)] + extra)
  written = json.loads(out.read_text())
  assert written == json.loads(json.dumps(result))
  assert written['device'] == 'cpu' and written['backend'] == 'cpu'
  (r,) = written['results']
  assert r['robot'] == 'hopper' and r['epochs'] == 2
  assert r['windows_per_s'] > 0 and r['time_to_plateau_s'] > 0
  # An ensemble scores its mean, and one member beside it.
  assert set(r['open_loop']) == {'model', 'stays', 'linear'} | (
      {'members'} if extra else set())
  assert set(r['open_loop']['model']) == {'1', '10'}
  assert r['members'] == (2 if extra else 1)
  assert len(r['history']['val_seq']) == 2


def test_evaluate_horizon_no_window_reaches(model):
  short = linear_dataset(num_envs=4, steps=60, episode=(5, 10))
  report = model.evaluate(short, horizons=(1, 10, 50))
  json.dumps(report, allow_nan=False)
  assert report['windows_valid']['50'] == 0
  assert report['model']['mse']['50'] is None
  assert report['model']['mse']['1'] is not None
  assert any('no window' in n for n in report['notes'])
  assert any('evaluated data itself' in n for n in report['notes'])


@pytest.mark.parametrize('weight_decay', [0.0, 1e-2])
def test_cosine_schedule_ends_at_final_fraction(weight_decay):
  from zsl_jax.selfmodel.training import make_optimizer
  cfg = FitConfig(learning_rate=1e-2, lr_schedule='cosine', max_epochs=3,
                  batch_size=4, windows_per_epoch=8, lr_final_fraction=0.1,
                  weight_decay=weight_decay)
  opt = make_optimizer(cfg)
  params = {'w': jnp.zeros(())}
  state = opt.init(params)
  sizes = []
  # A constant gradient: Adam's step is then the learning rate itself.
  for _ in range(cfg.max_epochs * cfg.num_batches + 1):
    upd, state = opt.update({'w': jnp.ones(())}, state, params)
    sizes.append(float(-upd['w']))
  assert sizes[0] == pytest.approx(1e-2, rel=1e-3)
  assert sizes[-1] == pytest.approx(1e-3, rel=1e-2, abs=1e-5)
  assert all(a >= b - 1e-9 for a, b in zip(sizes, sizes[1:]))
  with pytest.raises(ValueError, match='lr_schedule'):
    FitConfig(lr_schedule='linear')


def test_epoch_line_one_model_and_members():
  from zsl_jax.selfmodel import epoch_line
  m = dict(train_loss=0.5, train_seq=0.25, val_seq=0.125, val_single=0.0625,
           seconds=2.0, windows_per_s=1234.4)
  assert epoch_line(3, m) == ('epoch 3: loss 0.5 train_seq 0.25 val_seq '
                              '0.125 val_single 0.0625 (2.00 s, 1234 '
                              'windows/s)')
  # An ensemble's per-member lists: their mean.
  k = dict(m, val_seq=[0.1, 0.3], train_loss=[1.0, 2.0])
  assert 'loss 1.5 ' in epoch_line(0, k) and 'val_seq 0.2 ' in epoch_line(0, k)


# -- column weights and monitor columns ------------------------------------------
def test_column_weights_and_per_column_losses(model, split):
  train, _ = split
  starts = jnp.asarray(all_starts(train, 10)[:64])
  s0, acts, tg = data_lib.gather_windows(train.obs, train.actions,
                                         train.next_obs, starts, 10)
  mask = jnp.ones((64, 10), bool).at[:7, 4:].set(False)
  batch = losses.normalize_batch(model.normalizer, s0, acts, tg, mask)
  call = lambda **kw: losses.selfmodel_loss(
      model.params, batch, config=model.config, normalizer=model.normalizer,
      **kw)
  plain, pm = call(per_dim=True)
  for k in ('recon', 'single', 'seq', 'loss'):
    assert pm[f'{k}_per_dim'].shape == (D,)
    # The columns' mean is the loss over all of them.
    np.testing.assert_allclose(pm[f'{k}_per_dim'].mean(), pm[k], rtol=1e-5)
  ones, _ = call(column_weights=losses.normalized_weights(np.ones(D)))
  np.testing.assert_allclose(ones, plain, rtol=1e-6)
  # Any weights: the mean of the weighted columns (weights scaled to mean 1).
  raw = np.arange(1.0, D + 1)
  w = losses.normalized_weights(raw)
  np.testing.assert_allclose(w.mean(), 1.0, rtol=1e-6)
  weighted, wm = call(column_weights=w)
  for k in ('recon', 'single', 'seq'):
    np.testing.assert_allclose(wm[k], np.mean(w * pm[f'{k}_per_dim']),
                               rtol=1e-5)
  assert not np.isclose(weighted, plain)
  # One column alone: its own loss.
  only = losses.normalized_weights(np.eye(D)[2])
  np.testing.assert_allclose(call(column_weights=only)[1]['seq'],
                             pm['seq_per_dim'][2], rtol=1e-5)


def test_fit_config_columns_round_trip_and_checks(split):
  cfg = dataclasses.replace(RESUME, column_weights=[['vel_x', 4]],
                            monitor_columns=['vel_x', 'z'])
  assert cfg.column_weights == (('vel_x', 4.0),)  # lists become tuples
  hash(cfg)
  assert FitConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
  w = np.asarray(cfg.weights_for(NAMES))
  assert w.shape == (D,) and np.isclose(w.mean(), 1)
  assert np.isclose(w[NAMES.index('vel_x')] / w[0], 4)
  assert FitConfig().weights_for(NAMES) is None
  # Groups: the base's columns (not qpos:/qvel:), the joints'; later wins.
  grouped = FitConfig(column_weights=(('base', 3.0), ('z', 0.0)),
                      monitor_columns=('joints', 'vel_x'))
  gw = np.asarray(grouped.weights_for(NAMES))
  joint = np.array([n.startswith(('qpos:', 'qvel:')) for n in NAMES])
  assert 0 < joint.sum() < D - 1
  assert np.allclose(gw[joint], gw[joint][0]) and gw[NAMES.index('z')] == 0
  base = ~joint & (np.array(NAMES) != 'z')
  np.testing.assert_allclose(gw[base] / gw[joint][0], 3)
  assert list(grouped.monitor_index(NAMES)) == sorted(
      list(np.flatnonzero(joint)) + [NAMES.index('vel_x')])
  assert list(cfg.monitor_index(NAMES)) == [NAMES.index('vel_x'),
                                            NAMES.index('z')]
  for bad in (dict(column_weights=(('vel_x', -1.0),)),
              dict(column_weights=(('vel_x', 1.0), ('vel_x', 2.0))),
              dict(monitor_columns=('z', 'z'))):
    with pytest.raises(ValueError):
      FitConfig(**bad)
  train, val = split
  seen = []
  for bad in (dict(column_weights=(('gyro_x', 2.0),)),
              dict(monitor_columns=('vel_x', 'sin_yaw')),
              dict(column_weights=tuple((n, 0.0) for n in NAMES))):
    with pytest.raises(ValueError, match='not a sensor|weight 0'):
      fit(train, val, SMALL, dataclasses.replace(RESUME, **bad),
          progress_fn=lambda e, m: seen.append(e))
  assert not seen  # refused before the first epoch
  from zsl_jax.selfmodel.cli import parse_column_weights
  assert parse_column_weights('vel_x=5, qpos:thigh=0.5,') == (
      ('vel_x', 5.0), ('qpos:thigh', 0.5))
  for text in ('vel_x', 'vel_x=fast', '=3'):
    with pytest.raises(ValueError, match='NAME=WEIGHT'):
      parse_column_weights(text)


def test_fit_monitors_only_the_named_columns(split, tmp_path):
  from zsl_jax.selfmodel import training
  train, val = split
  cols = ('vel_x', 'z')
  cfg = dataclasses.replace(RESUME, max_epochs=3, monitor_columns=cols,
                            column_weights=(('vel_x', 3.0),))
  out = str(tmp_path / 'cols')
  # A checkpoint from before the two fields existed resumes: its record's
  # fit_config lacks them, which means their defaults.
  first = dataclasses.replace(cfg, max_epochs=1, monitor_columns=(),
                              column_weights=())
  fit(train, val, SMALL, first, out_dir=out)
  path = pathlib.Path(out) / checkpoints.TRAIN_DIR / '1' / 'record' / 'metadata'
  rec = json.loads(path.read_text())
  del rec['fit_config']['column_weights'], rec['fit_config'][
      'monitor_columns']
  path.write_text(json.dumps(rec))
  more = dataclasses.replace(first, max_epochs=2)
  _, h = fit(train, val, SMALL, more, out_dir=out)
  assert h['resumed_from'] == 1 and h['epochs_run'] == 2
  # But another monitor is another fit.
  with pytest.raises(ValueError, match='fit settings'):
    fit(train, val, SMALL, dataclasses.replace(cfg, max_epochs=2),
        out_dir=out)

  model, hist = fit(train, val, SMALL, cfg)
  config = model.config
  vm = jax.device_get(training.make_eval_fn(config, cfg)(
      model.params, model.normalizer,
      tuple(jnp.asarray(x) for x in (val.obs, val.actions, val.next_obs,
                                     val.dones)),
      jnp.asarray(training._val_starts(val, cfg))))
  idx = [NAMES.index(c) for c in cols]
  want = float(np.mean(vm['seq_per_dim'][idx]))
  # The best epoch was chosen on those columns' open-loop error...
  np.testing.assert_allclose(hist['best_val'], want, rtol=1e-5)
  np.testing.assert_allclose(
      training.monitor_scores(vm, cfg, NAMES), [want], rtol=1e-6)
  # ... not the whole state's, which the history keeps unweighted.
  assert not np.isclose(want, vm['seq'])
  np.testing.assert_allclose(hist['val_seq'][hist['best_epoch']], vm['seq'],
                             rtol=1e-5)


def test_gru_kernel_matches_the_equations():
  """The Pallas kernel (in the interpreter here) computes the XLA step, for
  an elementwise-projected and a GEMM-projected input, under vmap over
  rows (folded into one launch), over members and nested, with the XLA
  step's derivatives; and the 'pallas' cell is the 'fused' one."""
  from zsl_jax.selfmodel import gru_step as gs
  from zsl_jax.selfmodel.networks import GRU_CELLS
  hidden = 64
  cfg = gs.KernelConfig(block_rows=16, block_cols=32, block_k=16)
  step = lambda h, x, w: gs.gru_kernel(h, x, w, elementwise_inputs=8,
                                       config=cfg, interpret=True)
  ref = lambda h, x, w: gs.gru_equations(h, x, w, elementwise_inputs=8)

  def weights(key, n_in, lead=()):
    shapes = [(n_in, hidden)] * 3 + [(hidden,)] * 3 + [(hidden, hidden)] * 3
    ks = jax.random.split(key, gs.N_WEIGHTS)
    return tuple(0.3 * jax.random.normal(k, (*lead, *s))
                 for k, s in zip(ks, shapes + [(hidden,)]))

  close = lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5)
  for n_in in (3, 17):  # projected by multiply-adds; by a product
    w = weights(jax.random.PRNGKey(n_in), n_in)
    h = jax.random.normal(jax.random.PRNGKey(1), (5, 7, hidden))
    x = jax.random.normal(jax.random.PRNGKey(2), (5, 7, n_in))
    want = ref(h, x, w)
    assert float(jnp.abs(want - h).max()) > 0.1
    close(step(h, x, w), want)
    rows = jax.vmap(lambda a, b: step(a, b, w))
    flat_h, flat_x = h.reshape(35, hidden), x.reshape(35, n_in)
    close(rows(flat_h, flat_x), want.reshape(35, hidden))
    text = str(jax.make_jaxpr(rows)(flat_h, flat_x))
    assert text.count('pallas_call') == 1
    assert 'grid=(1, 3, 2)' in text  # 35 rows padded to 3 blocks, not 35
    wm = weights(jax.random.PRNGKey(9), n_in, (4,))
    hm = jax.random.normal(jax.random.PRNGKey(3), (6, 4, hidden))
    xm = jax.random.normal(jax.random.PRNGKey(4), (6, n_in))
    members = lambda f: jax.vmap(lambda hh, xx: jax.vmap(
        lambda ww, h1: f(h1, xx, ww))(wm, hh))
    close(jax.jit(members(step))(hm, xm), members(ref)(hm, xm))
    loss = lambda f: lambda h_, x_, w_: jnp.sum(jnp.sin(f(h_, x_, w_)))
    for a, b in zip(jax.grad(loss(step), (0, 1, 2))(h, x, w),
                    jax.grad(loss(ref), (0, 1, 2))(h, x, w)):
      jax.tree.map(close, a, b)
    close(jax.jacfwd(lambda x_: step(h[0, 0], x_, w))(x[0, 0]),
          jax.jacfwd(lambda x_: ref(h[0, 0], x_, w))(x[0, 0]))
  # Leading dims broadcast as in the equations (one h, several inputs).
  close(step(h[0, 0], x[0], w), ref(h[0, 0], x[0], w))
  with pytest.raises(ValueError, match='weight shapes'):
    step(h, x[..., :3], w)
  with pytest.raises(ValueError, match='power of 2'):
    gs.KernelConfig(block_rows=48)
  assert not gs.kernel_tiles(48) and gs.kernel_tiles(256)
  # The cell: same params, same step as 'fused' (H = 64 tiles by default).
  h = jax.random.normal(jax.random.PRNGKey(5), (6, hidden))
  x = jax.random.normal(jax.random.PRNGKey(6), (6, 3))
  fused = GRU_CELLS['fused'](features=hidden)
  params = fused.init(jax.random.PRNGKey(0), h, x)
  close(GRU_CELLS['pallas'](features=hidden).apply(params, h, x)[0],
        fused.apply(params, h, x)[0])
