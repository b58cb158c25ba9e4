"""Tests of the self-model ensemble and the model env's uncertainty options.

CPU, tiny sizes. The fits share one synthetic linear system laid out as
hopper data (test_selfmodel's); the model-env tests use random-init
halfcheetah models (it never falls, so only the time limit ends episodes)
whose members are planted copies: identical where the test wants agreement,
perturbed where it wants disagreement. No MJX physics runs here except in
the transfer benchmark's smoke test.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import pathlib
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from brax.envs.wrappers import training as brax_wrappers

import zsl_jax
from zsl_jax import envs
from zsl_jax.policy.model_env import ModelEnv, initial_states
from zsl_jax.selfmodel import (EnsembleModel, FitConfig, SelfModel,
                               SelfModelConfig, checkpoints, disagreement,
                               disagreement_stats, fit, fit_ensemble,
                               fit_outcome, load)
from zsl_jax.selfmodel.ensemble import bootstrap_starts
from zsl_jax.selfmodel.fall_head import FallHeadConfig



def _sibling(name: str):
  """A module of this folder (pytest runs in importlib mode: tests/ is not
  on sys.path)."""
  path = pathlib.Path(__file__).resolve().parent / f'{name}.py'
  spec = importlib.util.spec_from_file_location(f'_zsl_{name}', path)
  mod = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(mod)
  return mod


# test_selfmodel's synthetic linear system in hopper's layout.
linear_dataset = _sibling('test_selfmodel').linear_dataset
SMALL = SelfModelConfig(hidden_size=16, decoder_layers=(16,))
FIT = FitConfig(seq_len=20, batch_size=16, windows_per_epoch=16 * 8,
                max_epochs=3, patience=3, learning_rate=3e-3, val_windows=64,
                val_batch_size=32)
ROBOT = 'halfcheetah'
SPEC = envs.sensor_spec(ROBOT)
D, A = SPEC.size, 6


def _same(a, b) -> bool:
  return all(jax.tree_util.tree_leaves(jax.tree_util.tree_map(
      lambda x, y: bool(np.array_equal(x, y)), a, b)))


def _max_diff(a, b) -> float:
  return max(float(np.abs(np.asarray(x) - np.asarray(y)).max()) for x, y in
             zip(jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)))


# -- fitted models, shared -----------------------------------------------------
@pytest.fixture(scope='module')
def split():
  return linear_dataset(scale=np.linspace(0.1, 10.0, 10)).split(
      num_val_envs=4)


@pytest.fixture(scope='module')
def single(split):
  return fit(*split, SMALL, FIT)


@pytest.fixture(scope='module')
def ens1(split):
  return fit_ensemble(*split, SMALL, FIT, num_members=1)


@pytest.fixture(scope='module')
def ens3(split, tmp_path_factory):
  out = str(tmp_path_factory.mktemp('ens3') / 'model')
  model, history = fit_ensemble(*split, SMALL, FIT, num_members=3,
                                out_dir=out)
  return model, history, out


def test_k1_ensemble_is_the_single_fit(single, ens1, ens3, split):
  (m, h), (e, g) = single, ens1
  assert isinstance(e, EnsembleModel) and e.num_members == 1
  # The vmapped program may round differently from the plain one: float
  # tolerance, not bit equality (on this CPU they agree to ~1e-7).
  assert _max_diff(m.params, e.member(0).params) < 1e-5
  assert _same(m.normalizer, e.normalizer) and _same(m.linear, e.linear)
  np.testing.assert_allclose([v[0] for v in g['val_seq']], h['val_seq'],
                             rtol=1e-5)
  np.testing.assert_allclose([v[0] for v in g['train_loss']],
                             h['train_loss'], rtol=1e-5)
  assert g['best_epoch'] == [h['best_epoch']]
  assert g['stop_reason'] == h['stop_reason']
  _, val = split
  s0, acts = jnp.asarray(val.obs[:, 0]), jnp.asarray(val.actions[:, :15])
  np.testing.assert_allclose(e.imagine(s0, acts), m.imagine(s0, acts),
                             rtol=1e-4, atol=1e-4)
  # Member 0 of any ensemble takes fit()'s keys: it is that fit too.
  assert _max_diff(m.params, ens3[0].member(0).params) < 1e-5


def test_members_differ_after_training(ens3, split):
  model, history, _ = ens3
  train, val = split
  k = model.num_members
  for i in range(k):
    for j in range(i + 1, k):
      assert _max_diff(model.member(i).params, model.member(j).params) > 1e-2
  # Every member learned (validation L_seq fell) ...
  first, last = np.asarray(history['val_seq'][0]), np.asarray(
      history['val_seq'][-1])
  assert first.shape == (k,) and np.all(last < first)
  # ... and they disagree about held-out open loops.
  s0, acts = jnp.asarray(val.obs[:, 0]), jnp.asarray(val.actions[:, :15])
  d = model.disagreement(s0, acts)
  assert d.shape == (val.num_envs, 15) and float(d.mean()) > 1e-3
  # The mean's squared error is at most the members' average (convexity):
  # what evaluate() reports as 'model' and 'members'.
  report = model.evaluate(val, train=train)
  json.dumps(report, allow_nan=False)
  for h in report['horizons']:
    assert report['model']['mse'][str(h)] <= report['members']['mse'][
        str(h)] + 1e-9
  stats = disagreement_stats(model, val, horizon=FIT.seq_len)
  q = stats['quantiles']
  assert stats['horizon'] == FIT.seq_len and len(stats['curve']) == 20
  assert 0 < q['0.5'] <= q['0.9'] <= q['0.99'] <= q['1.0']


def test_ensemble_shapes_and_api(ens3, split):
  model, _, _ = ens3
  _, val = split
  k, d, a, hsz = 3, 10, 3, SMALL.hidden_size
  h = model.init_hidden((5,))
  assert h['gru'].shape == (k, 5, hsz) and h['state'].shape == (k, 5, d)
  s0 = jnp.asarray(val.obs[:, 0][:4])
  acts = jnp.asarray(val.actions[:4, :7])
  h = model.observe(model.init_hidden((4,)), s0)
  h2, members = model.predict_members(h, acts[:, 0])
  assert members.shape == (k, 4, d) and h2['gru'].shape == (k, 4, hsz)
  _, mean = model.predict(h, acts[:, 0])
  np.testing.assert_allclose(mean, members.mean(0), rtol=1e-6)
  assert model.reconstruct(h).shape == (4, d)
  per = model.imagine_members(s0, acts)
  assert per.shape == (k, 4, 7, d)
  np.testing.assert_allclose(per[:, :, 0], members, rtol=1e-5, atol=1e-5)
  np.testing.assert_allclose(model.imagine(s0, acts), per.mean(0), rtol=1e-5,
                             atol=1e-5)
  mu, spread = model.imagine_with_spread(s0, acts)
  np.testing.assert_allclose(spread, per.std(0), rtol=1e-5, atol=1e-6)
  assert mu.shape == spread.shape == (4, 7, d)
  for i in range(k):  # member(i) is that member as a SelfModel
    np.testing.assert_allclose(model.member(i).imagine(s0, acts), per[i],
                               rtol=1e-5, atol=1e-5)
  jitted = jax.jit(lambda m, s, x: m.imagine_members(s, x))(model, s0, acts)
  np.testing.assert_allclose(jitted, per, rtol=1e-5, atol=1e-5)
  policy = lambda obs, key: jnp.zeros(obs.shape[:-1] + (a,))
  states, actions, mem = model.rollout(policy, s0, 6, jax.random.PRNGKey(0),
                                       return_members=True)
  assert states.shape == (4, 6, d) and actions.shape == (4, 6, a)
  assert mem.shape == (k, 4, 6, d)
  np.testing.assert_allclose(states, mem.mean(0), rtol=1e-5, atol=1e-6)
  np.testing.assert_allclose(mem, model.imagine_members(s0, actions),
                             rtol=1e-4, atol=1e-4)


def test_disagreement_definition():
  # Two members 2 apart in every dim: std 1 per dim, mean over dims 1.
  x = jnp.stack([jnp.zeros((4, 3)), 2 * jnp.ones((4, 3))])
  np.testing.assert_allclose(disagreement(x), np.ones(4))
  # One dim of three disagrees: a third of it.
  y = x.at[:, :, 1:].set(0.0)
  np.testing.assert_allclose(disagreement(y), np.full(4, 1 / 3), rtol=1e-6)
  assert float(disagreement(jnp.ones((1, 2, 3))).max()) == 0.0  # K = 1


def test_save_load_round_trip(ens3, single, split, tmp_path):
  model, hist, out = ens3
  for loaded in (load(out), EnsembleModel.load(out),
                 load(model.save(str(tmp_path / 'copy')))):
    assert isinstance(loaded, EnsembleModel) and loaded.num_members == 3
    assert loaded.config == model.config
    assert _same((model.params, model.normalizer, model.linear),
                 (loaded.params, loaded.normalizer, loaded.linear))
  # The training checkpoint reloads as an ensemble too.
  assert _same(checkpoints.load_training_model(out).params, model.params)
  # Its last epoch's weights: a member's equal its best exactly where its
  # best epoch was the last (here every member's; the next test has none).
  last = checkpoints.load_training_model(out, params='last')
  run = hist['epochs_run']
  for m, b in enumerate(hist['best_epoch']):
    assert _same(last.member(m).params, model.member(m).params) == (
        b == run - 1), (m, hist['best_epoch'], run)
  with pytest.raises(ValueError, match="'best' or 'last'"):
    checkpoints.load_training_model(out, params='first')
  with pytest.raises(ValueError, match='ensemble of 3'):
    SelfModel.load(out)
  path = single[0].save(str(tmp_path / 'single'))
  assert isinstance(load(str(tmp_path / 'single')), SelfModel)
  with pytest.raises(ValueError, match='single self-model'):
    EnsembleModel.load(str(tmp_path / 'single'))
  assert pathlib.Path(path).is_dir()
  # A fit of another kind or K refuses the folder.
  train, val = split
  with pytest.raises(ValueError, match='ensemble of 3.*single model'):
    fit(train, val, SMALL, FIT, out_dir=out)
  with pytest.raises(ValueError, match='ensemble of 3.*ensemble of 2'):
    fit_ensemble(train, val, SMALL, FIT, num_members=2, out_dir=out)


def test_randomized_prior(split, tmp_path):
  """A prior keeps its random init through a fit (weight decay on), differs
  per member, enters the prediction times beta, and saves with the model."""
  from zsl_jax.selfmodel.ensemble import ensemble_initial_state
  train, val = split
  cfg = dataclasses.replace(SMALL, prior_scale=1.0)
  fcfg = dataclasses.replace(FIT, max_epochs=2, weight_decay=0.1)
  out = str(tmp_path / 'prior')
  model, _ = fit_ensemble(train, val, cfg, fcfg, num_members=3, out_dir=out)
  assert set(model.params) == {'corrector', 'predictor', 'decoder', 'prior'}
  init = ensemble_initial_state(model.config, fcfg, 3)['params']
  assert _same(model.params['prior'], init['prior'])  # untouched ...
  assert _max_diff(model.params['decoder'], init['decoder']) > 1e-3  # ...
  prior = model.params['prior']['out']['kernel']  # [K, 16, D]
  assert float(jnp.abs(prior[0] - prior[1]).max()) > 1e-2  # one per member
  # The prediction is the trained decoder's plus beta times the prior's:
  # linear in beta (imagine feeds no decoded state back into the GRUs).
  s0, acts = jnp.asarray(val.obs[:, 0]), jnp.asarray(val.actions[:, :5])
  at = lambda beta: dataclasses.replace(model, config=dataclasses.replace(
      model.config, prior_scale=beta)).imagine(s0, acts)
  step = at(2.0) - at(1.0)
  assert float(jnp.abs(step).mean()) > 1e-2
  no_prior = dataclasses.replace(model, params={
      k: v for k, v in model.params.items() if k != 'prior'},
      config=dataclasses.replace(model.config, prior_scale=0.0))
  np.testing.assert_allclose(no_prior.imagine(s0, acts), at(1.0) - step,
                             rtol=1e-4, atol=1e-4)
  loaded = load(out)
  assert loaded.config.prior_scale == 1.0
  assert _same(loaded.params, model.params)
  # Without a prior the params tree is what it always was.
  assert 'prior' not in SelfModel.create(
      SMALL.for_data('hopper', (), train.obs.shape[-1],
                     train.actions.shape[-1]), jax.random.PRNGKey(0)).params


class _Interrupt(Exception):
  pass


def _pop_json(path: pathlib.Path, *keys: str):
  """Removes keys[-1] from the dict at keys[:-1] of the JSON file at path
  (an orbax record or meta), as a file written before that key would lack
  it; returns the removed value."""
  data = json.loads(path.read_text())
  node = data
  for k in keys[:-1]:
    node = node[k]
  value = node.pop(keys[-1])
  path.write_text(json.dumps(data))
  return value


def test_resume_and_divergence(ens3, split, tmp_path):
  whole, hist, _ = ens3
  train, val = split
  out = str(tmp_path / 'resume')

  def stop(epoch, metrics):
    if epoch == 1:
      raise _Interrupt

  with pytest.raises(_Interrupt):
    fit_ensemble(train, val, SMALL, FIT, num_members=3, out_dir=out,
                 progress_fn=stop)
  # Resume it as a checkpoint written before prior_scale existed: its
  # record's model config lacks the field, which reads as the default (0).
  records = list(pathlib.Path(out).glob('train/*/record/metadata'))
  assert records
  for f in records:
    assert _pop_json(f, 'model_config', 'prior_scale') == 0.0
  again, h2 = fit_ensemble(train, val, SMALL, FIT, num_members=3,
                           out_dir=out)
  assert h2['resumed_from'] == 2 and h2['val_seq'] == hist['val_seq']
  outcome = fit_outcome(h2)  # per-member figures as plain lists
  assert json.loads(json.dumps(outcome)) == outcome
  assert len(outcome['best_val']) == 3 and outcome['resumed_from'] == 2
  assert _same(again.params, whole.params)
  # The same for a saved model whose meta predates the field.
  meta = pathlib.Path(out) / 'selfmodel' / 'meta' / 'metadata'
  assert _pop_json(meta, 'config', 'prior_scale') == 0.0
  old = load(out)
  assert old.config == again.config and _same(old.params, again.params)
  # A learning rate that blows every member up: the fit stops, warns and
  # keeps the params of the epoch before.
  more = dataclasses.replace(FIT, max_epochs=4, patience=4,
                             learning_rate=1e30, grad_clip=1e30)
  with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter('always')
    model, h3 = fit_ensemble(train, val, SMALL, more, num_members=3,
                             out_dir=out)
  assert h3['stop_reason'].startswith('diverged in epoch 3'), h3
  assert any('diverged' in str(w.message) for w in caught)
  assert len(h3['val_seq']) == 3 and _same(model.params, whole.params)


def test_bootstrap(split, tmp_path):
  # 10 rows of 4 window starts each, as all_starts lays them out.
  starts = np.stack(np.meshgrid(np.arange(10), np.arange(4), indexing='ij'),
                    -1).reshape(-1, 2)
  b = bootstrap_starts(starts, 3, seed=0)
  assert b.shape == (3, 40, 2)
  for m in b:
    rows, counts = np.unique(m[:, 0], return_counts=True)
    assert np.all(counts % 4 == 0)  # whole rows: every start of a drawn row
    assert len(rows) < 10  # drawn with replacement: some rows left out
    for r in rows:  # each drawn row's starts are that row's, all of them
      ts = m[m[:, 0] == r, 1]
      assert sorted(set(ts)) == [0, 1, 2, 3]
  assert not np.array_equal(b[0], b[1])  # each member its own resample
  np.testing.assert_array_equal(b, bootstrap_starts(starts, 3, seed=0))
  uneven = starts[starts[:, 1] < np.where(starts[:, 0] < 5, 4, 2)]
  assert bootstrap_starts(uneven, 2, seed=0).shape == (2, len(uneven), 2)
  one = dataclasses.replace(FIT, max_epochs=1)
  out = str(tmp_path / 'boot')
  model, history = fit_ensemble(*split, SMALL, one, num_members=2,
                                bootstrap=True, out_dir=out)
  assert history['bootstrap'] and model.num_members == 2
  assert np.all(np.isfinite(history['val_seq'][0]))
  # The record says what was resampled; one without the key (written before
  # it, perhaps by the old window-start bootstrap) resumes with a warning.
  two = dataclasses.replace(one, max_epochs=2)
  (f,) = pathlib.Path(out).glob('train/*/record/metadata')
  assert _pop_json(f, 'bootstrap_unit') == 'rows'
  with pytest.warns(UserWarning, match='does not record what its bootstrap'):
    _, h2 = fit_ensemble(*split, SMALL, two, num_members=2, bootstrap=True,
                         out_dir=out)
  assert h2['resumed_from'] == 1 and len(h2['val_seq']) == 2
  with warnings.catch_warnings(record=True) as caught:  # its own record has
    warnings.simplefilter('always')                     # the key: silent
    _, h3 = fit_ensemble(*split, SMALL, dataclasses.replace(one, max_epochs=3),
                         num_members=2, bootstrap=True, out_dir=out)
  assert h3['resumed_from'] == 2
  assert not [w for w in caught if 'bootstrap' in str(w.message)]


# -- the model env with planted members ----------------------------------------
def _base() -> SelfModel:
  config = SMALL.for_data(ROBOT, SPEC.names, D, A)
  return SelfModel.create(config, jax.random.PRNGKey(0))


def _with(model: SelfModel, fn) -> SelfModel:
  params = jax.tree_util.tree_map(lambda x: x, model.params)
  return model.replace(params=fn(params))


def _offset(c):
  """Member whose decoder output is shifted by c in every (normalised) dim."""
  def fn(p):
    p['decoder']['out']['bias'] = p['decoder']['out']['bias'] + c
    return p
  return fn


def _action0(scale):
  """Member whose predictor reads action dim 0 differently: the same model
  wherever action[0] == 0, another one elsewhere."""
  def fn(p):
    for gate in ('ir', 'iz', 'in'):
      k = p['predictor'][gate]['kernel']
      p['predictor'][gate]['kernel'] = k.at[0].add(scale)
    return p
  return fn


@pytest.fixture(scope='module')
def planted():
  base = _base()
  return {
      'same': EnsembleModel.from_members([base] * 3),
      'offset': EnsembleModel.from_members(
          [base, _with(base, _offset(0.3)), _with(base, _offset(-0.3))]),
      'action0': EnsembleModel.from_members(
          [base, _with(base, _action0(2.0)), _with(base, _action0(-2.0))]),
      'four': EnsembleModel.from_members(
          [_with(base, _offset(0.2 * i)) for i in range(4)]),
  }


def _obs0():
  return jnp.zeros((D,)).at[SPEC.index('z')].set(0.6)


def _one_step(env, action, key=0, step=None):
  state = env.reset_from(_obs0(), jax.random.PRNGKey(key))
  return (step or jax.jit(env.step))(state, action)


def test_disagreement_metric_is_the_std_across_members(planted):
  env = ModelEnv(planted['offset'], ROBOT, 'walk')
  nxt = _one_step(env, jnp.zeros(A))
  # Offsets 0, +c, -c in every normalised dim: std c * sqrt(2 / 3).
  np.testing.assert_allclose(nxt.metrics['disagreement'],
                             0.3 * math.sqrt(2 / 3), rtol=1e-4)
  same = _one_step(ModelEnv(planted['same'], ROBOT, 'walk'), jnp.zeros(A))
  assert float(same.metrics['disagreement']) < 1e-6
  # The mean of the offsets is 0: the mean prediction is the base model's.
  np.testing.assert_allclose(nxt.obs, same.obs, rtol=1e-5, atol=1e-5)


def test_penalty_and_threshold_act_where_members_disagree(planted):
  model = planted['action0']
  plain = ModelEnv(model, ROBOT, 'walk')
  penal = ModelEnv(model, ROBOT, 'walk', disagreement_penalty=2.0)
  halt = ModelEnv(model, ROBOT, 'walk', disagreement_threshold=0.05,
                  halt_penalty=1.5)
  agree, differ = jnp.zeros(A).at[1].set(0.5), jnp.zeros(A).at[0].set(1.0)
  for action, disagrees in ((agree, False), (differ, True)):
    p, q, r = (_one_step(e, action) for e in (plain, penal, halt))
    d = float(p.metrics['disagreement'])
    assert (d > 0.05) == disagrees, d
    if not disagrees:
      assert d < 1e-6
    # The penalty: reward -= 2 * disagreement, the task reward unchanged.
    np.testing.assert_allclose(q.reward, p.reward - 2.0 * d, rtol=1e-5,
                               atol=1e-6)
    np.testing.assert_allclose(q.metrics['task_reward'], p.reward, rtol=1e-6)
    np.testing.assert_allclose(q.obs, p.obs)
    # The threshold: the episode ends there, that step earns -halt_penalty.
    assert float(r.done) == float(disagrees)
    assert float(r.metrics['halted']) == float(disagrees)
    assert float(r.reward) == (-1.5 if disagrees else float(p.reward))
    assert float(p.done) == 0.0


def test_penalty_floor_charges_only_the_excess(planted):
  model = planted['action0']
  plain = ModelEnv(model, ROBOT, 'walk')
  differ = jnp.zeros(A).at[0].set(1.0)
  p = _one_step(plain, differ)
  d = float(p.metrics['disagreement'])
  assert d > 0.05
  # A floor below the planted disagreement: only what is above it costs.
  low = ModelEnv(model, ROBOT, 'walk', disagreement_penalty=2.0,
                 penalty_floor=0.25 * d)
  np.testing.assert_allclose(_one_step(low, differ).reward,
                             p.reward - 2.0 * 0.75 * d, rtol=1e-5, atol=1e-6)
  # A floor above it: the step is free, as where the members agree.
  high = ModelEnv(model, ROBOT, 'walk', disagreement_penalty=2.0,
                  penalty_floor=2.0 * d)
  np.testing.assert_allclose(_one_step(high, differ).reward, p.reward,
                             rtol=1e-6)
  with pytest.raises(ValueError, match='needs a disagreement_penalty'):
    ModelEnv(model, ROBOT, 'walk', penalty_floor=0.1)
  with pytest.raises(ValueError, match='penalty_floor must be >= 0'):
    ModelEnv(model, ROBOT, 'walk', disagreement_penalty=1.0,
             penalty_floor=-1.0)


def test_reward_penalty_charges_the_members_reward_spread(planted):
  model = planted['action0']
  plain = ModelEnv(model, ROBOT, 'walk')
  lcb = ModelEnv(model, ROBOT, 'walk', reward_penalty=3.0)
  vx = SPEC.index(SPEC.forward)
  agree, differ = jnp.zeros(A).at[1].set(0.5), jnp.zeros(A).at[0].set(1.0)
  for action, disagrees in ((agree, False), (differ, True)):
    p, q = _one_step(plain, action), _one_step(lcb, action)
    # Each member's own walk reward is its own forward velocity.
    own = [m.predict(m.observe(m.init_hidden(()), _obs0()), action)[1][vx]
           for m in (model.member(k) for k in range(3))]
    spread = float(np.std(own))
    assert (spread > 1e-3) == disagrees, spread
    np.testing.assert_allclose(q.metrics['reward_spread'], spread,
                               rtol=1e-4, atol=1e-6)
    # A lower confidence bound: reward -= 3 x spread; what the policy sees
    # and the task's own reward are the plain env's.
    np.testing.assert_allclose(q.reward, p.reward - 3.0 * spread,
                               rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(q.metrics['task_reward'], p.reward, rtol=1e-6)
    np.testing.assert_allclose(q.obs, p.obs)
  assert 'reward_spread' not in p.metrics
  with pytest.raises(ValueError, match='reward_penalty must be >= 0'):
    ModelEnv(model, ROBOT, 'walk', reward_penalty=-1.0)
  with pytest.raises(ValueError, match='needs an ensemble'):
    ModelEnv(_base(), ROBOT, 'walk', reward_penalty=1.0)


def test_member_choice_steps_that_member(planted):
  model = planted['four']
  for mode in ('episode', 'step'):
    env = ModelEnv(model, ROBOT, 'walk', member=mode)
    step = jax.jit(env.step)
    seen = set()
    for key in range(8):
      nxt = _one_step(env, jnp.full(A, 0.3), key, step)
      k = int(nxt.pipeline_state.member)
      seen.add(k)
      h = model.member(k).observe(model.member(k).init_hidden(()), _obs0())
      _, want = model.member(k).predict(h, jnp.full(A, 0.3))
      np.testing.assert_allclose(nxt.obs, want, rtol=1e-5, atol=1e-5)
    assert len(seen) > 1, (mode, seen)


@pytest.fixture(scope='module')
def cheetah_data():
  # Random states of halfcheetah's layout: row starts, a reset at t = 5.
  e, t = 6, 10
  rng = np.random.default_rng(0)
  dones = np.zeros((e, t), bool)
  dones[:, 4] = True
  meta = {'robot': ROBOT, 'sensor_names': list(SPEC.names), 'action_size': A}
  return zsl_jax.data.Dataset(
      obs=rng.normal(size=(e, t, D)).astype(np.float32),
      actions=rng.uniform(-1, 1, (e, t, A)).astype(np.float32),
      next_obs=rng.normal(size=(e, t, D)).astype(np.float32), dones=dones,
      terminated=dones.copy(), meta=meta)


def _run_wrapped(env, num_envs=8, episodes=10, length=3):
  """Steps brax's training wrappers (auto-reset after ``length`` steps);
  returns per step the members [T, E], done [T, E] and obs [T, E, D]."""
  wrapped = brax_wrappers.wrap(env, episode_length=length)
  state = jax.jit(wrapped.reset)(jax.random.split(jax.random.PRNGKey(3),
                                                  num_envs))
  step = jax.jit(wrapped.step)
  members, dones, obs = [], [], []
  for _ in range(episodes * length):
    state = step(state, jnp.full((num_envs, A), 0.3))
    members.append(np.asarray(state.pipeline_state.member))
    dones.append(np.asarray(state.done))
    obs.append(np.asarray(state.obs))
  return np.array(members), np.array(dones), np.array(obs)


def test_episode_member_is_redrawn_after_auto_reset(planted, cheetah_data):
  env = ModelEnv(planted['four'], ROBOT, 'walk', reset='dataset',
                 dataset=cheetah_data, member='episode')
  members, dones, _ = _run_wrapped(env)
  length = 3
  assert np.all(dones[length - 1::length] == 1)
  assert np.all(dones[np.arange(len(dones)) % length != length - 1] == 0)
  # One member per episode: steps 1 and 2 of each episode agree (step 3 is
  # the done step, whose state the auto-reset has restored).
  per_episode = members[0::length]  # [episodes, envs]
  np.testing.assert_array_equal(per_episode, members[1::length])
  # ... and a new draw per episode, not the first reset's forever: every
  # slot sees more than one member over its 10 episodes.
  for slot in per_episode.T:
    assert len(set(slot.tolist())) > 1, slot
  assert set(per_episode.ravel().tolist()) == {0, 1, 2, 3}


def test_step_member_changes_within_an_episode(planted, cheetah_data):
  env = ModelEnv(planted['four'], ROBOT, 'walk', reset='dataset',
                 dataset=cheetah_data, member='step')
  members, _, _ = _run_wrapped(env, episodes=2, length=10)
  for slot in members[:9].T:  # the first episode's steps
    assert len(set(slot.tolist())) > 1, slot


def test_dataset_starts_every_episode(planted, cheetah_data):
  data_states = cheetah_data.obs.reshape(-1, D)
  starts = initial_states(cheetah_data)
  env = ModelEnv(planted['same'], ROBOT, 'walk', reset='dataset',
                 dataset=cheetah_data, dataset_starts=1.0)
  _, dones, obs = _run_wrapped(env)
  restarts = obs[dones == 1]  # the auto-reset's restored obs
  dist = np.abs(restarts[:, None] - data_states[None]).max(-1).min(-1)
  assert np.all(dist < 1e-6)  # all are dataset states ...
  from_starts = np.abs(restarts[:, None] - starts[None]).max(-1).min(-1)
  assert np.mean(from_starts > 1e-6) > 0.5  # ... mostly not episode starts
  # Drawn anew per episode, not one per slot forever.
  per_slot = obs[2::3]  # [episodes, envs, D]
  for e in range(per_slot.shape[1]):
    assert len({tuple(np.round(x, 5)) for x in per_slot[:, e]}) > 1
  # With a fraction of 0 the restarts are the data's episode starts only.
  env0 = ModelEnv(planted['same'], ROBOT, 'walk', reset='dataset',
                  dataset=cheetah_data, dataset_starts=0.0)
  _, dones, obs = _run_wrapped(env0, episodes=4)
  restarts = obs[dones == 1]
  assert np.all(np.abs(restarts[:, None] - starts[None]).max(-1).min(-1)
                < 1e-6)


def test_single_model_env_is_unchanged_and_options_checked(planted,
                                                           cheetah_data):
  base = _base()
  env = ModelEnv(base, ROBOT, 'walk')
  state = env.reset_from(_obs0())
  nxt = env.step(state, jnp.full(A, 0.3))
  assert state.info == {} and 'disagreement' not in nxt.metrics
  h = base.observe(base.init_hidden(()), _obs0())
  _, want = base.predict(h, jnp.full(A, 0.3))
  np.testing.assert_array_equal(nxt.obs, want)
  # K = 1 ensemble: the same steps (to float rounding), disagreement 0.
  one = ModelEnv(EnsembleModel.from_members([base]), ROBOT, 'walk')
  n1 = one.step(one.reset_from(_obs0()), jnp.full(A, 0.3))
  np.testing.assert_allclose(n1.obs, nxt.obs, rtol=1e-5, atol=1e-6)
  assert float(n1.metrics['disagreement']) == 0.0
  for kw in ({'member': 'episode'}, {'disagreement_penalty': 1.0},
             {'disagreement_threshold': 0.1}):
    with pytest.raises(ValueError, match='needs an ensemble'):
      ModelEnv(base, ROBOT, 'walk', **kw)
  ens = planted['same']
  for kw, match in (({'member': 'sometimes'}, 'member'),
                    ({'disagreement_penalty': -1.0}, 'penalty'),
                    ({'disagreement_threshold': 0.0}, 'threshold'),
                    ({'dataset_starts': 1.5}, 'dataset_starts'),
                    ({'dataset_starts': 0.5}, 'need a dataset')):
    with pytest.raises(ValueError, match=match):
      ModelEnv(ens, ROBOT, 'walk', **kw)
  # dataset_starts needs no ensemble.
  ModelEnv(base, ROBOT, 'walk', dataset=cheetah_data, dataset_starts=0.5)


def test_reanchor_restarts_the_open_loop_from_the_prediction(planted):
  base = _base()
  a = jnp.full(A, 0.3)

  def run(env, n):
    state, obs = env.reset_from(_obs0()), []
    step = jax.jit(env.step)
    for _ in range(n):
      state = step(state, a)
      obs.append(state.obs)
    return obs

  plain = run(ModelEnv(base, ROBOT, 'walk'), 5)
  # Every step: each prediction is one step from the corrector's reading
  # of the last prediction.
  every = run(ModelEnv(base, ROBOT, 'walk', reanchor_every=1), 3)
  h = base.observe(base.init_hidden(()), _obs0())
  _, p1 = base.predict(h, a)
  _, p2 = base.predict(base.observe(base.init_hidden(()), p1), a)
  np.testing.assert_allclose(every[0], p1, rtol=1e-5, atol=1e-6)
  np.testing.assert_allclose(every[1], p2, rtol=1e-5, atol=1e-5)
  assert not np.allclose(every[1], plain[1], rtol=1e-4, atol=1e-5)
  # Every 3 steps: the plain open loop up to step 3, another one after.
  three = run(ModelEnv(base, ROBOT, 'walk', reanchor_every=3), 5)
  for t in range(3):
    np.testing.assert_allclose(three[t], plain[t], rtol=1e-5, atol=1e-6)
  assert not np.allclose(three[3], plain[3], rtol=1e-4, atol=1e-5)
  # An ensemble's members all restart from the observation returned.
  ens = ModelEnv(planted['offset'], ROBOT, 'walk', reanchor_every=1)
  s1 = ens.step(ens.reset_from(_obs0()), a)
  s2 = ens.step(s1, a)
  want = planted['offset'].observe(planted['offset'].init_hidden(()), s1.obs)
  got = s1.pipeline_state.hidden
  for x, y in zip(jax.tree_util.tree_leaves(got),
                  jax.tree_util.tree_leaves(want)):
    np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6)
  assert np.all(np.isfinite(s2.obs))
  for bad in (-1, 2.5):
    with pytest.raises(ValueError, match='reanchor_every'):
      ModelEnv(base, ROBOT, 'walk', reanchor_every=bad)


# -- CLI -----------------------------------------------------------------------
def test_cli_fit_members_and_flags(tmp_path, capsys):
  from zsl_jax import cli
  from zsl_jax.policy.cli import model_env_options
  path = linear_dataset(num_envs=20, steps=40).save(str(tmp_path / 'd.npz'))
  out = tmp_path / 'ens'
  assert cli.main(['fit', '--data', path, '--out', str(out), '--epochs', '2',
                   '--batch-size', '16', '--seq-len', '20', '--hidden', '16',
                   '--windows-per-epoch', '64', '--members', '2',
                   '--prior-scale', '0.5', '--no-progress']) == 0
  assert 'disagreement' in capsys.readouterr().out
  report = json.loads((out / 'open_loop_error.json').read_text())
  assert report['fit']['num_members'] == 2 and 'members' in report
  assert report['disagreement']['quantiles']['0.99'] > 0
  assert report['model_config']['prior_scale'] == 0.5
  assert isinstance(load(str(out)), EnsembleModel)
  assert 'prior' in load(str(out)).params
  parser = cli.build_parser()
  args = parser.parse_args(['train', '--model', 'm', '--task', 'walk',
                            '--member', 'step', '--dataset-starts', '0.5'])
  assert model_env_options(args) == {'member': 'step', 'dataset_starts': 0.5}
  args = parser.parse_args(['train', '--model', 'm', '--task', 'walk'])
  assert model_env_options(args) == {}  # only what the user set
  args = parser.parse_args(['run', '--robot', 'ant', '--members', '5',
                            '--disagreement-penalty', '0.5',
                            '--penalty-floor', '0.2'])
  assert args.members == 5 and model_env_options(args) == {
      'disagreement_penalty': 0.5, 'penalty_floor': 0.2}
  args = parser.parse_args(['train', '--model', 'm', '--task', 'walk',
                            '--reward-penalty', '2'])
  assert model_env_options(args) == {'reward_penalty': 2.0}
  # Uncertainty options without an ensemble: refused before any work.
  assert cli.main(['run', '--robot', 'hopper', '--tiny', '--reward-penalty',
                   '1', '--out', str(tmp_path / 'run')]) == 2
  assert '--members' in capsys.readouterr().err
  assert cli.main(['run', '--robot', 'hopper', '--tiny', '--member', 'step',
                   '--out', str(tmp_path / 'run')]) == 2
  assert '--members' in capsys.readouterr().err


# -- the benchmark -------------------------------------------------------------
def _transfer_module():
  path = pathlib.Path(__file__).resolve().parents[1] / 'benchmarks' / \
      'transfer.py'
  spec = importlib.util.spec_from_file_location('bench_transfer', path)
  mod = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(mod)
  return mod


def test_transfer_reanchor_flags():
  bench = _transfer_module()
  base = ['--robot', 'hopper', '--option', 'mean']
  args = bench.parse(base + ['--reanchor-every', '5',
                             '--forecast-reanchor', '10,20'])
  # Training with restarts is a ModelEnv option like the others; the
  # chained forecasts are extra forecasts, not options of the training.
  assert bench.env_options(args, {}, None, None) == {'member': 'mean',
                                                     'reanchor_every': 5}
  assert args.forecast_reanchor == [10, 20]
  assert bench.env_options(bench.parse(base), {}, None, None) == {
      'member': 'mean'}
  with pytest.raises(SystemExit):
    bench.parse(base + ['--forecast-reanchor', '0'])


def test_transfer_benchmark_tiny(tmp_path):
  bench = _transfer_module()
  data = linear_dataset(num_envs=21, steps=60).save(str(tmp_path / 'd.npz'))
  common = ['--tiny', '--robot', 'hopper', '--data', data, '--work-dir',
            str(tmp_path / 'work')]
  # Every option at once on the ensemble: the threshold (calibrated),
  # member per episode, a penalty above a floor (calibrated) and dataset
  # starts.
  argv = common + ['--option', 'threshold', '--member', 'episode',
                   '--penalty', '0.5', '--penalty-floor-quantile', '0.5',
                   '--dataset-starts', '0.5', '--reward-penalty', '0.2',
                   '--fall-head', '--label', 'combo',
                   '--ppo', 'episode_length=15', '--eval-seed', '7',
                   '--forecasts', 'episode,step', '--forecast-reanchor', '1']
  result = bench.main(argv)
  path = pathlib.Path(result['path'])
  written = json.loads(path.read_text())
  assert written == json.loads(json.dumps({k: v for k, v in result.items()
                                           if k != 'path'}))
  assert written['kind'] == 'transfer' and written['members'] == 3
  assert written['seed'] == 0 and written['eval_seed'] == 7
  assert written['eval']['seed'] == 7  # what the MJX evaluation was given
  assert path.name == 'transfer_hopper_walk_combo_eval7_s0_tiny.json'
  assert written['device'] == 'cpu' and written['backend'] == 'cpu'
  assert written['ppo_config']['episode_length'] == 15
  opts = written['model_env_options']
  assert opts['member'] == 'episode' and opts['disagreement_penalty'] == 0.5
  assert opts['dataset_starts'] == 0.5 and opts['reward_penalty'] == 0.2
  quantiles = written['fit']['disagreement']['quantiles']
  assert opts['penalty_floor'] == pytest.approx(quantiles['0.5'])
  assert opts['disagreement_threshold'] == pytest.approx(
      written['fit']['disagreement']['quantiles']['0.99'])
  assert written['prediction_options'] == {'member': 'episode'}
  # --fall-head: fitted beside the model, in PPO's env and in the forecast.
  assert written['fall_head']['train_fall_rate'] > 0
  assert not written['fall_head']['cached']
  # The default l2 is chosen among several on held-out windows.
  assert len(written['fall_head']['l2_val_bce']) > 1
  assert written['fall_head']['l2'] in FallHeadConfig().l2
  assert written['eval']['model_env_options']['fall_head']['num_members'] == 3
  assert (pathlib.Path(written['fit']['path']) / 'fall_head.npz').exists()
  for k in ('mjx_return', 'distance', 'model_predicted_return',
            'random_return', 'model_disagreement', 'ppo_s'):
    assert isinstance(written[k], float) and math.isfinite(written[k]), k
  gap = written['transfer_gap']
  assert gap == pytest.approx(abs(written['model_predicted_return'] -
                                  written['mjx_return']) /
                              abs(written['mjx_return']))
  assert written['model_steps'] > 0 and not written['fit']['cached']
  # --forecasts: the trained choice's forecast is the evaluation's own (same
  # starts and keys); another choice is another rollout of the ensemble.
  fc = written['forecasts']
  assert set(fc) == {'episode', 'step', 'reanchor1'}
  # The chain of 1-step open loops: the trained choice's rollout otherwise
  # (same starts, keys and head). Here the model's episodes end at their
  # first step (the calibrated threshold halts them), so there is nothing
  # to restart and it is the same rollout; the restart itself is
  # test_reanchor_restarts_the_open_loop_from_the_prediction's.
  assert written['eval']['model']['length_mean'] == 1
  assert fc['reanchor1']['return'] == pytest.approx(
      written['model_predicted_return'], rel=1e-6)
  assert fc['reanchor1']['gap'] == pytest.approx(
      abs(fc['reanchor1']['return'] - written['mjx_return']) /
      abs(written['mjx_return']))
  # The reward-spread penalty's bound: the forecast less 0.2 x the members'
  # reward spread along the same path, below it where the members differ.
  assert written['model_lcb_return'] < written['model_predicted_return']
  assert written['transfer_gap_lcb'] == pytest.approx(
      abs(written['model_lcb_return'] - written['mjx_return']) /
      abs(written['mjx_return']))
  assert fc['episode']['return'] == pytest.approx(
      written['model_predicted_return'], rel=1e-6)
  assert fc['episode']['length'] == written['eval']['model']['length_mean']
  assert fc['step']['gap'] == pytest.approx(
      abs(fc['step']['return'] - written['mjx_return']) /
      abs(written['mjx_return']))
  # The penalised forecast: the forecast less 0.5 x the disagreement above
  # the floor, summed along its own episodes.
  model = written['eval']['model']
  assert 0 <= model['disagreement_excess_mean'] <= model['disagreement_mean']
  assert written['model_penalised_return'] == pytest.approx(
      model['return_mean'] - 0.5 * model['disagreement_excess_mean'] *
      model['length_mean'])
  assert written['model_penalised_return'] <= written['model_predicted_return']
  assert written['transfer_gap_penalised'] == pytest.approx(
      abs(written['model_penalised_return'] - written['mjx_return']) /
      abs(written['mjx_return']))
  # The same configuration again is skipped; the fitted model is cached
  # (--prepare of an ensemble option finds it), the single one is not yet.
  assert bench.main(argv)['skipped']
  models = tmp_path / 'work' / 'models' / 'hopper'
  assert (models / 'ensemble_k3_s0' / 'fit_record.json').exists()
  prep = bench.main(common + ['--prepare', '--option', 'mean'])
  assert prep['members'] == 3 and prep['fit']['cached']
  # --fit-keep last: a model of its own, from the same fit resumed (no
  # epoch trained again), holding that fit's last-epoch weights.
  last = bench.main(common + ['--prepare', '--option', 'mean',
                              '--fit-keep', 'last'])
  assert not last['fit']['cached'] and last['fit']['keep'] == 'last'
  assert last['fit']['resumed_from'] == prep['fit']['epochs_run'] == \
      last['fit']['epochs_run']
  assert _same(checkpoints.load_model(
      str(models / 'ensemble_k3_s0_last')).params,
               checkpoints.load_training_model(
                   str(models / 'ensemble_k3_s0'), params='last').params)
  prep = bench.main(common + ['--prepare', '--option', 'single'])
  assert prep['members'] == 1 and not prep['fit']['cached']
  assert 'disagreement' not in prep['fit'] and prep['fit']['open_loop']
  # Column weights and monitor columns: a model of its own.
  prep = bench.main(common + ['--prepare', '--option', 'single',
                              '--column-weights', 'base=3',
                              '--monitor-columns', 'vel_x,qpos:thigh_joint'])
  assert not prep['fit']['cached']
  assert prep['fit']['fit_config']['column_weights'] == [['base', 3.0]]
  assert prep['fit']['fit_config']['monitor_columns'] == [
      'vel_x', 'qpos:thigh_joint']
  assert (models / 'single_s0_cw-base3_mon-vel_x-qposthigh_joint' /
          'fit_record.json').exists()
  prep = bench.main(common + ['--prepare', '--option', 'single',
                              '--weight-decay', '0.5', '--fit-seq-len', '8',
                              '--fit-epochs', '1', '--fit-keep', 'last'])
  assert prep['fit']['fit_config']['weight_decay'] == 0.5
  assert prep['fit']['fit_config']['keep'] == prep['fit']['keep'] == 'last'
  # --fit-epochs caps the tiny fit too (its own cap is 2).
  assert prep['fit']['fit_config']['max_epochs'] == 1
  assert prep['fit']['epochs_run'] == 1
  assert prep['fit']['fit_config']['seq_len'] == 8
  assert (models / 'single_s0_n8_wd0.5_last' / 'fit_record.json').exists()
  timing = bench.main(common + ['--time-fit', '--time-members', '2',
                                '--time-epochs', '2'])
  (row,) = timing['ensembles']
  assert row['members'] == 2 and row['ratio_to_one_fit'] > 0
  assert timing['model_config']['robot'] == 'hopper'
  assert timing['model_config']['state_size'] > 0


def test_transfer_refuses_a_model_cached_under_another_epoch_cap():
  # The cap is not in the model's folder name; a cached fit of another cap
  # is refused unless it stopped on patience within the asked cap.
  check = _transfer_module().check_cached_epochs
  capped = {'fit_config': {'max_epochs': 12}, 'epochs_run': 12,
            'stop_reason': 'max_epochs (12) reached'}
  check('m', capped, 12)
  for asked in (11, 200):
    with pytest.raises(ValueError, match='--fit-epochs 12'):
      check('m', capped, asked)
  early = {'fit_config': {'max_epochs': 200}, 'epochs_run': 15,
           'stop_reason': 'plateau: no validation improvement in 10 epochs '
                           '(best epoch 5)'}
  check('m', early, 15)
  check('m', early, 40)
  with pytest.raises(ValueError, match='ran 15'):
    check('m', early, 14)
  check('m', {}, 5)  # a record before fit configs were kept


def test_transfer_summary(tmp_path):
  bench = _transfer_module()

  def run(label, seed, ret, dist, pred, option=None, ppo_seed=None,
          robot='halfcheetah'):
    rec = {'kind': 'transfer', 'robot': robot, 'task': 'walk',
           'label': label, 'option': option or label, 'seed': seed,
           'members': 1 if label == 'single' else 5, 'mjx_return': ret,
           'distance': dist, 'model_predicted_return': pred,
           'transfer_gap': abs(pred - ret) / abs(ret), 'random_return': 0.0,
           'model_disagreement': None, 'model_env_options': {},
           'eval': {'replay': {'mse': {'10': 0.1 * (seed + 1)}}},
           'ppo_config': {'seed': seed if ppo_seed is None else ppo_seed}}
    if ppo_seed is not None and label.startswith('new'):
      rec['ppo_seed'] = ppo_seed  # what --ppo-seed records
    if option == 'penalty':  # c = 2, disagreement 0.5 over 10 steps: -10
      rec['model_env_options'] = {'disagreement_penalty': 2.0}
      rec['eval']['model'] = {'return_mean': pred, 'disagreement_mean': 0.5,
                              'length_mean': 10.0}
    bench.write_json(str(tmp_path / f'{robot}_{label}_{seed}_{ppo_seed}.json'),
                     rec)

  for s in range(3):
    run('single', s, 10.0 + s, 1.0, 30.0)
    run('episode', s, 30.0, 2.5, 32.0)
  run('single_short', 0, 5.0, 4.0, 9.0, option='single')  # a variant
  # PPO seeds on fit seed 0: --ppo-seed's records and the older labels
  # that name the seed (X_ppoN with ppo_config.seed N) are runs of X; a
  # label whose suffix is not its PPO seed stays a row of its own.
  run('new', 0, 20.0, 2.0, 25.0, option='penalty', ppo_seed=11)
  run('new', 0, 40.0, 4.0, 45.0, option='penalty', ppo_seed=12)
  run('new_ppo13', 0, 60.0, 6.0, 65.0, option='penalty', ppo_seed=13)
  run('new_ppo5', 0, 1.0, 1.0, 1.0, option='penalty')
  # A baseline that went backwards: no distance ratio.
  run('single', 0, -5.0, -0.5, 30.0, robot='ant')
  run('episode', 0, 5.0, 0.5, 30.0, robot='ant')
  # A baseline inside its own standard error of zero (0.13 ± 1.85 m over
  # three): no ratio either, however far the option went.
  for s, d in enumerate((0.1, 2.0, -1.7)):
    run('single', s, 1.0, d, 30.0, robot='hopper')
    run('episode', s, 1.0, 1.0, 30.0, robot='hopper')
  # An option with a fit the baseline lacks: the ratio is over the shared
  # fits (2 over 1), not all of the option's (4 over 1).
  for s, d in enumerate((2.0, 2.0, 8.0)):
    if s < 2:
      run('single', s, 1.0, 1.0, 30.0, robot='walker2d')
    run('episode', s, 1.0, d, 30.0, robot='walker2d')
  # --forecasts on two of halfcheetah's episode runs: gaps 0.1 and 0.3 under
  # member per step.
  for s, g in ((0, 0.1), (1, 0.3)):
    f = tmp_path / f'halfcheetah_episode_{s}_None.json'
    rec = json.loads(f.read_text())
    rec['forecasts'] = {'step': {'return': 30.0 * (1 + g), 'gap': g,
                                 'distance': 1.0, 'length': 10.0}}
    rec['eval']['replay']['forward_velocity'] = {
        'name': 'vel_x', 'real_mean': 2.0, 'replay_mean': 1.0 + 2.0 * s}
    f.write_text(json.dumps(rec))
  summary = bench.main(['--summary', str(tmp_path), '--out',
                        str(tmp_path / 't.md')])
  by = lambda robot: {r['label']: r for r in summary['rows']
                      if r['robot'] == robot}
  fc = by('halfcheetah')['episode']['forecasts']['step']
  assert fc['median'] == pytest.approx(0.2) and fc['within'] == [1, 2]
  assert by('halfcheetah')['single']['forecasts'] == {}
  assert ('| halfcheetah | episode | step | 36 ± 4.2 | 20.0 % (1/2) | '
          '20.0 % |') in (tmp_path / 't.md').read_text()
  assert by('hopper')['episode']['distance_over_single'] is None
  assert by('hopper')['single']['distance_over_single'] is None
  assert by('walker2d')['episode']['distance'] == pytest.approx(4.0)
  assert by('walker2d')['episode']['distance_over_single'] == \
      pytest.approx(2.0)
  ant = by('ant')
  assert ant['episode']['distance_over_single'] is None
  # (the 2x target needs a baseline that walked: not met, not divided)
  assert ant['episode']['targets'] == {'gap': False, 'not_worse': True,
                                       'distance_2x': False}
  rows = by('halfcheetah')
  assert rows['new']['runs'] == [[0, 11], [0, 12], [0, 13]]
  assert rows['new']['seeds'] == [0]
  assert rows['new']['mjx_return'] == pytest.approx(40.0)
  assert rows['new']['mjx_return_std'] == pytest.approx(20.0)
  assert rows['new_ppo5']['runs'] == [[0, 0]]
  # Penalised forecasts 15, 35, 55 against MJX 20, 40, 60: all below it.
  assert rows['new']['model_penalised_return'] == pytest.approx(35.0)
  assert rows['new']['penalised_below_mjx'] == [3, 3]
  assert rows['new']['transfer_gap_penalised'] == pytest.approx(
      (5 / 20 + 5 / 40 + 5 / 60) / 3)
  assert rows['new_ppo5']['penalised_below_mjx'] == [1, 1]  # 1 - 10 vs 1
  assert rows['single']['penalised_below_mjx'] is None
  assert rows['single']['mjx_return'] == pytest.approx(11.0)
  assert rows['single']['mjx_return_std'] == pytest.approx(1.0)
  assert rows['single']['replay_10'] == pytest.approx(0.2)
  # The replay's speed over MJX's, where the records keep it (episode's
  # fits 0 and 1 below): 0.5 and 1.5, mean 1.0; the older records, n/a.
  assert rows['episode']['replay_speed'] == pytest.approx(1.0)
  assert rows['episode']['replay_speed_std'] == pytest.approx(2 ** -0.5)
  assert rows['single']['replay_speed'] is None
  assert rows['episode']['distance_over_single'] == pytest.approx(2.5)
  assert rows['single_short']['distance_over_single'] == pytest.approx(4.0)
  assert rows['episode']['targets'] == {'gap': True, 'not_worse': True,
                                        'distance_2x': True}
  assert rows['single']['targets'] == {'gap': False}
  # Paired with the baseline's run of the same fit, PPO and eval seeds:
  # episode went 1.5 m further on each of three, returns 20, 19, 18 higher.
  paired = rows['episode']['paired']
  assert (paired['pairs'], paired['further'], paired['higher_return']) == \
      (3, 3, 3)
  assert paired['distance_diff'] == pytest.approx(1.5)
  assert paired['distance_diff_std'] == pytest.approx(0.0)
  assert paired['mjx_return_diff'] == pytest.approx(19.0)
  assert paired['mjx_return_diff_std'] == pytest.approx(1.0)
  assert rows['single']['paired'] is None
  assert rows['new']['paired'] is None  # PPO seeds 11-13: no twin
  assert rows['single_short']['paired']['pairs'] == 1
  assert rows['single_short']['paired']['further'] == 1
  assert ant['episode']['paired']['distance_diff'] == pytest.approx(1.0)
  # A null eval_seed pairs by the fit seed, as a missing one does.
  assert bench._pair_key({'seed': 2, 'ppo_seed': 11, 'eval_seed': None}) == \
      (2, 11, 2)
  assert bench._pair_key({'seed': 2, 'ppo_seed': 11, 'eval_seed': 0}) == \
      (2, 11, 0)
  text = (tmp_path / 't.md').read_text()
  assert '| 2.50 | 3/3, +1.500 ± 0.000 | gap yes' in text
  assert '| halfcheetah | episode | 5 | 3 (3) |' in text
  assert '| halfcheetah | new | 5 | 3 (1) |' in text
  assert '35 ± 20 (3/3) | 15.3 ± 8.7 % |' in text
  # --ppo-seed: PPO's seed and its own file; the evaluation keeps --seed.
  args = bench.parse(['--tiny', '--option', 'penalty', '--seed', '1',
                      '--ppo-seed', '11'])
  assert bench.ppo_config(args).seed == 11
  assert bench.result_name(args) == \
      'transfer_halfcheetah_walk_penalty_ppo11_s1_tiny.json'
  assert bench.ppo_config(bench.parse(['--tiny', '--seed', '1'])).seed == 1
  assert bench.result_name(bench.parse(['--seed', '1'])) == \
      'transfer_halfcheetah_walk_single_s1.json'
  # --eval-seed: the evaluation's key apart from the fit seed (default it).
  args = bench.parse(['--seed', '2', '--ppo-seed', '11', '--eval-seed', '0'])
  assert bench.eval_seed(args) == 0 and bench.ppo_config(args).seed == 11
  assert bench.result_name(args) == \
      'transfer_halfcheetah_walk_single_ppo11_eval0_s2.json'
  assert bench.eval_seed(bench.parse(['--seed', '2'])) == 2
  # --velocity-frame heading: data, models and the default label apart.
  args = bench.parse(['--robot', 'ant', '--option', 'penalty',
                      '--velocity-frame', 'heading', '--seed', '1'])
  assert bench.result_name(args) == 'transfer_ant_walk_penalty_heading_s1.json'
  assert bench.data_tag(args) == '_heading'
  assert bench.model_tag(args).startswith('_heading')
  assert bench.label_of(bench.parse(['--velocity-frame', 'heading', '--label',
                                     'x'])) == 'x'
  assert bench.data_tag(bench.parse(['--robot', 'ant'])) == ''
  # --fit-monitor: the fit's own folder (a model picked on another metric
  # is another model), the default's folder unchanged; with --fit-keep.
  args = bench.parse(['--fit-monitor', 'loss', '--fit-keep', 'last'])
  assert bench.model_tag(args) == '_byloss_last'
  assert bench.fit_overrides(args) == {'monitor': 'loss', 'keep': 'last'}
  assert bench.model_tag(bench.parse(['--fit-monitor', 'seq'])) == ''


def test_transfer_summary_folders_and_settings(tmp_path):
  """--summary reads several folders; runs of one label whose settings
  differ (a default that changed between sessions) are not averaged."""
  bench = _transfer_module()

  def run(folder, label, seed, penalty, ret):
    rec = {'kind': 'transfer', 'robot': 'hopper', 'task': 'walk',
           'label': label, 'option': label, 'seed': seed, 'members': 3,
           'mjx_return': ret, 'distance': 1.0, 'model_predicted_return': ret,
           'transfer_gap': 0.0, 'random_return': 0.0,
           'model_disagreement': 0.1, 'eval': {},
           'model_env_options': {'member': 'mean',
                                 'disagreement_penalty': penalty},
           'ppo_config': {'seed': seed, 'episode_length': 200},
           'fit': {'fit_config': {'seed': seed, 'max_epochs': 12},
                   'model_config': {'hidden_size': 256}}}
    (tmp_path / folder).mkdir(exist_ok=True)
    bench.write_json(str(tmp_path / folder / f'{label}_{seed}.json'), rec)

  run('a', 'penalty', 0, 1.0, 10.0)
  run('b', 'penalty', 1, 10.0, 20.0)
  run('b', 'penalty', 2, 10.0, 40.0)
  # A calibrated threshold differs per fit: the same setting.
  for seed, t in ((0, 0.2), (1, 0.3)):
    run('a', 'threshold', seed, 0.0, 5.0)
    path = tmp_path / 'a' / f'threshold_{seed}.json'
    rec = json.loads(path.read_text())
    rec['model_env_options']['disagreement_threshold'] = t
    path.write_text(json.dumps(rec))
  summary = bench.main(['--summary', str(tmp_path / 'a'), str(tmp_path / 'b')])
  rows = {r['label']: r for r in summary['rows']}
  assert set(rows) == {'penalty [disagreement_penalty=1.0]',
                       'penalty [disagreement_penalty=10.0]', 'threshold'}
  assert rows['penalty [disagreement_penalty=10.0]']['mjx_return'] == \
      pytest.approx(30.0)
  assert rows['threshold']['seeds'] == [0, 1]
  only_b = bench.summarize(str(tmp_path / 'b'))
  assert [r['label'] for r in only_b['rows']] == ['penalty']
  # A record from before FitConfig.keep pools with keep='best' (its
  # default), not with keep='last'.
  path = tmp_path / 'b' / 'penalty_2.json'
  rec = json.loads(path.read_text())
  for keep, want in (('best', ['penalty']),
                     ('last', ['penalty [keep=best]', 'penalty [keep=last]'])):
    rec['fit']['fit_config']['keep'] = keep
    path.write_text(json.dumps(rec))
    labels = sorted(r['label'] for r in bench.summarize(
        str(tmp_path / 'b'))['rows'])
    assert labels == want, labels
  del rec['fit']['fit_config']['keep']
  path.write_text(json.dumps(rec))
  # Nor does a fit of another size pool with them.
  path = tmp_path / 'b' / 'penalty_2.json'
  rec = json.loads(path.read_text())
  rec['fit']['model_config']['hidden_size'] = 128
  path.write_text(json.dumps(rec))
  rows = bench.summarize(str(tmp_path / 'b'))['rows']
  labels = sorted(r['label'] for r in rows)
  assert labels == ['penalty [hidden_size=128]', 'penalty [hidden_size=256]']
  # --relabel pools one setting named two ways; settings still split it.
  rec['fit']['model_config']['hidden_size'] = 256
  path.write_text(json.dumps(rec))
  run('a', 'penalty10', 3, 10.0, 60.0)
  summary = bench.main(['--summary', str(tmp_path / 'a'), str(tmp_path / 'b'),
                        '--relabel', 'penalty10=penalty'])
  rows = {r['label']: r for r in summary['rows']}
  assert rows['penalty [disagreement_penalty=10.0]']['seeds'] == [1, 2, 3]
  assert rows['penalty [disagreement_penalty=10.0]']['mjx_return'] == \
      pytest.approx(40.0)
  assert 'penalty10' not in rows and 'penalty [disagreement_penalty=1.0]' in rows
  with pytest.raises(SystemExit):
    bench.parse(['--summary', 'x', '--relabel', 'penalty10'])
  # --pool-over: fits capped at other epochs pool when asked, not before.
  path = tmp_path / 'a' / 'penalty10_3.json'
  rec = json.loads(path.read_text())
  rec['fit']['fit_config']['max_epochs'] = 10
  rec['transfer_gap'] = 0.5
  path.write_text(json.dumps(rec))
  folders = [str(tmp_path / 'a'), str(tmp_path / 'b')]
  labels = {r['label'] for r in bench.summarize(
      folders, {'penalty10': 'penalty'})['rows']}
  assert 'penalty [max_epochs=10, disagreement_penalty=10.0]' in labels
  for key in ('max_epochs', 'fit.max_epochs'):
    rows = {r['label']: r for r in bench.summarize(
        folders, {'penalty10': 'penalty'}, pool_over=[key])['rows']}
    row = rows['penalty [disagreement_penalty=10.0]']
    assert row['seeds'] == [1, 2, 3]
    # gaps 0, 0, 0.5: median 0, two of three within the 10 % target
    assert row['transfer_gap_median'] == 0.0
    assert row['gap_within_target'] == [2, 3]
  out = tmp_path / 'pooled.md'
  bench.main(['--summary', *folders, '--relabel', 'penalty10=penalty',
              '--pool-over', 'max_epochs', '--out', str(out)])
  assert '| 16.7 ± 28.9 % | 0.0 % (2/3) |' in out.read_text()


def test_a_fit_whose_members_keep_their_first_epoch(split, tmp_path):
  # A min_delta no epoch can meet: every member keeps epoch 0's weights,
  # the fit warns, and the last epoch's weights are not the ones returned.
  out = str(tmp_path / 'first')
  cfg = dataclasses.replace(FIT, max_epochs=2, patience=2, min_delta=0.99)
  with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter('always')
    model, h = fit_ensemble(*split, SMALL, cfg, num_members=2, out_dir=out)
  assert h['best_epoch'] == [0, 0] and h['epochs_run'] == 2, h
  assert any('members [0, 1] kept their first epoch' in str(w.message)
             for w in caught)
  assert _same(checkpoints.load_training_model(out).params, model.params)
  last = checkpoints.load_training_model(out, params='last')
  for m in range(2):
    assert not _same(last.member(m).params, model.member(m).params)
  # keep='last' may change on resume: the finished fit gives its last
  # epoch's weights, runs no epoch and has no member held at epoch 0.
  with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter('always')
    relast, h2 = fit_ensemble(*split, SMALL,
                              dataclasses.replace(cfg, keep='last'),
                              num_members=2, out_dir=out)
  assert h2['resumed_from'] == 2 and h2['keep'] == 'last'
  assert not any('first epoch' in str(w.message) for w in caught)
  assert _same(relast.params, last.params)
  assert _same(checkpoints.load_model(out).params, last.params)
  assert fit_outcome(h2)['keep'] == 'last' and fit_outcome(h)['keep'] == 'best'


def test_a_fit_that_keeps_its_last_epoch(split, tmp_path):
  # The same unmeetable min_delta from scratch with keep='last': the model
  # is the last epoch's, saved as such, and no warning; the record's keep
  # is what load_training_model gives by default (an interrupted fit too).
  out = str(tmp_path / 'last')
  cfg = dataclasses.replace(FIT, max_epochs=2, patience=2, min_delta=0.99,
                            keep='last')
  with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter('always')
    model, h = fit_ensemble(*split, SMALL, cfg, num_members=2, out_dir=out)
  assert h['best_epoch'] == [0, 0] and h['keep'] == 'last'
  assert not any('first epoch' in str(w.message) for w in caught)
  for loaded in (checkpoints.load_training_model(out),
                 checkpoints.load_training_model(out, params='last'),
                 checkpoints.load_model(out)):
    assert _same(loaded.params, model.params)
  best = checkpoints.load_training_model(out, params='best')
  assert not _same(best.params, model.params)
  # One model alike.
  one, h1 = fit(*split, SMALL, cfg, out_dir=str(tmp_path / 'one'))
  assert _same(one.params, checkpoints.load_training_model(
      str(tmp_path / 'one'), params='last').params)
  assert not _same(one.params, checkpoints.load_training_model(
      str(tmp_path / 'one'), params='best').params)
  with pytest.raises(ValueError, match='keep'):
    FitConfig(keep='first')


def test_members_warn_of_a_member_kept_at_its_first_epoch():
  # Session 69: a member whose monitor never beat epoch 0 keeps epoch 0's
  # weights; penalised PPO in such an ensemble stood still. The fit warns.
  from zsl_jax.selfmodel.training import Members
  msg = Members(3).first_epoch({'best_epoch': [0, 5, 4]}, 6)
  assert msg is not None and 'members [0]' in msg and 'over 6' in msg
  assert 'members [0, 2]' in Members(3).first_epoch(
      {'best_epoch': [0, 5, 0]}, 6)
  assert Members(3).first_epoch({'best_epoch': [3, 5, 4]}, 6) is None
  # one epoch run: every member's best is its only epoch, nothing to say
  assert Members(3).first_epoch({'best_epoch': [0, 0, 0]}, 1) is None
  # a single model has no disagreement to inflate
  assert Members(None).first_epoch({'best_epoch': 0}, 6) is None
