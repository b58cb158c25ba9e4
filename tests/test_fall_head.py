"""The fall head (zsl_jax.selfmodel.fall_head) and ModelEnv's fall_head.

CPU, tiny sizes, no physics: random-init self-models of halfcheetah's layout
(it never falls by its rule, so every fall here is the head's; a
head is fit on a frozen model, so the model need not be trained for its
hidden state to carry the actions) on synthetic data whose falls follow a
planted rule.
"""

from __future__ import annotations

import dataclasses
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from zsl_jax import data as data_lib
from zsl_jax import envs
from zsl_jax.policy.model_env import ModelEnv
from zsl_jax.selfmodel import EnsembleModel, SelfModel, SelfModelConfig
from zsl_jax.selfmodel.fall_head import (FallHead, FallHeadConfig,
                                         feature_size, fit_fall_head,
                                         open_loop_features)

ROBOT = 'halfcheetah'
SPEC = envs.sensor_spec(ROBOT)
D, A = SPEC.size, 6
SMALL = SelfModelConfig(hidden_size=16, decoder_layers=(16,))
# A light l2: the planted rule is strong and the data small.
CONFIG = FallHeadConfig(seq_len=12, batch_size=64, steps=300,
                        learning_rate=3e-2, l2=1e-4, stat_windows=256,
                        val_windows=512)


def planted_falls(num_envs=24, steps=120, seed=0):
  """Random states and actions; an episode ends by a fall on the step whose
  action[0] is above 0.8 (about one step in ten), else after 60 steps."""
  rng = np.random.default_rng(seed)
  obs = rng.normal(size=(num_envs, steps, D)).astype(np.float32)
  acts = rng.uniform(-1, 1, (num_envs, steps, A)).astype(np.float32)
  fall = acts[..., 0] > 0.8
  dones = fall.copy()
  dones[:, 59::60] = True
  return data_lib.Dataset(
      obs=obs, actions=acts, next_obs=np.roll(obs, -1, axis=1), dones=dones,
      terminated=fall,
      meta={'robot': ROBOT, 'sensor_names': list(SPEC.names),
            'action_size': A})


@pytest.fixture(scope='module')
def model():
  config = SMALL.for_data(ROBOT, SPEC.names, D, A)
  return SelfModel.create(config, jax.random.PRNGKey(0))


@pytest.fixture(scope='module')
def fitted(model):
  train, val = planted_falls(seed=0), planted_falls(num_envs=8, seed=1)
  return fit_fall_head(model, train, val, CONFIG)


def test_head_learns_the_planted_falls(fitted):
  head, record = fitted
  # The hidden state after a step holds its action, so the head can tell
  # the falling steps apart on held-out rows...
  assert record['val_auc'] > 0.8, record
  assert record['val_bce'] < 0.8 * record['val_bce_constant'], record
  assert record['val_prob_at_falls'] > 3 * record['val_fall_rate'], record
  # ... and stays calibrated in the mean.
  assert record['val_mean_prob'] == pytest.approx(record['val_fall_rate'],
                                                  rel=0.5)
  assert 0.05 < record['train_fall_rate'] < 0.15


def test_head_chooses_its_l2_on_held_out_windows(model, fitted):
  # A weight of 1e3 leaves a constant head (cross-entropy at the constant's),
  # so the choice must fall on 1e-4, measured on half of the held-out
  # windows and reported on the other half.
  _, one = fitted
  config = dataclasses.replace(CONFIG, l2=(1e3, 1e-4))
  head, record = fit_fall_head(model, planted_falls(seed=0),
                               planted_falls(num_envs=8, seed=1), config)
  assert record['l2'] == 1e-4
  assert record['l2_val_bce']['0.0001'] < 0.8 * record['l2_val_bce']['1000']
  assert record['val_auc'] > 0.8, record
  assert 0.3 * one['val_steps'] < record['val_steps'] < 0.7 * one['val_steps']
  # The kept head is the chosen weight's: its weights are not the constant's.
  assert float(jnp.abs(head.w).max()) > 0.1
  assert one['l2'] == 1e-4 and 'l2_val_bce' not in one
  with pytest.raises(ValueError, match='needs held-out'):
    fit_fall_head(model, planted_falls(seed=0), None, config)


def test_head_on_open_loops_matches_the_env_step(model, fitted):
  head, _ = fitted
  ds = planted_falls(num_envs=2, steps=12, seed=3)
  s0, acts = jnp.asarray(ds.obs[:, 0]), jnp.asarray(ds.actions)
  x = open_loop_features(model, s0, acts)
  assert x.shape == (2, 12, feature_size(model))
  # The model env's probability at step 3 is the head on step 3's features.
  env = ModelEnv(model, ROBOT, 'walk', fall_head=head)
  state = env.reset_from(s0[0], jax.random.PRNGKey(0))
  for t in range(3):
    state = env.step(state, acts[0, t])
  want = jax.nn.sigmoid((x[0, 2] - head.mean) / head.std @ head.w + head.b)
  np.testing.assert_allclose(state.metrics['fall_prob'], want, rtol=1e-4,
                             atol=1e-6)


def test_save_load_and_shape_check(tmp_path, model, fitted):
  head, record = fitted
  path = head.save(str(tmp_path / 'fall_head.npz'), record)
  back = FallHead.load(path)
  h = model.observe(model.init_hidden(()), jnp.zeros(D))
  np.testing.assert_allclose(back.prob(h), head.prob(h), rtol=1e-6)
  assert FallHead.record_of(path)['val_auc'] == record['val_auc']
  ens = EnsembleModel.from_members([model, model])
  with pytest.raises(ValueError, match='fit a head for it'):
    ModelEnv(ens, ROBOT, 'walk', fall_head=head)
  # Another model of the same shape: its hidden states mean other things.
  other = SelfModel.create(model.config, jax.random.PRNGKey(9))
  with pytest.raises(ValueError, match='another self-model'):
    ModelEnv(other, ROBOT, 'walk', fall_head=back)


def _planted(model, bias: float, ensemble: bool = False) -> FallHead:
  f = feature_size(model)
  return FallHead(w=jnp.zeros(f), b=jnp.asarray(bias), mean=jnp.zeros(f),
                  std=jnp.ones(f), num_members=model.num_members,
                  ensemble=ensemble)


def test_env_ends_episodes_with_the_heads_probability(model):
  s0 = jnp.zeros(D)
  a = jnp.full(A, 0.1)
  plain = ModelEnv(model, ROBOT, 'walk')
  p0 = plain.step(plain.reset_from(s0), a)
  assert float(p0.done) == 0.0
  for bias, falls in ((30.0, True), (-30.0, False)):
    env = ModelEnv(model, ROBOT, 'walk', fall_head=_planted(model, bias),
                   fall_penalty=2.0)
    nxt = jax.jit(env.step)(env.reset_from(s0, jax.random.PRNGKey(1)), a)
    assert float(nxt.done) == float(falls)
    # A drawn fall is a fall: the fall cost charges it.
    np.testing.assert_allclose(nxt.reward, p0.reward - 2.0 * float(falls),
                               rtol=1e-5, atol=1e-6)
    assert float(nxt.metrics['task_reward']) == pytest.approx(
        float(p0.reward), rel=1e-6)
    # The prediction is unchanged (to jit's rounding).
    np.testing.assert_allclose(nxt.obs, p0.obs, rtol=1e-5, atol=1e-6)
  # p = 0.5: about half the steps end, over independent keys.
  env = ModelEnv(model, ROBOT, 'walk', fall_head=_planted(model, 0.0))
  step = jax.jit(jax.vmap(env.step))
  keys = jax.random.split(jax.random.PRNGKey(2), 400)
  states = jax.vmap(env.reset_from, in_axes=(None, 0))(s0, keys)
  done = np.asarray(step(states, jnp.tile(a, (400, 1))).done)
  assert 0.4 < done.mean() < 0.6, done.mean()


def test_ensemble_head_reads_every_member(model):
  other = SelfModel.create(model.config, jax.random.PRNGKey(5))
  ens = EnsembleModel.from_members([model, other])
  assert feature_size(ens) == 2 * feature_size(model)
  ds = planted_falls(seed=0)
  head, record = fit_fall_head(ens, ds, planted_falls(num_envs=8, seed=1),
                               CONFIG)
  assert head.ensemble and head.num_members == 2
  assert record['val_auc'] > 0.8, record
  env = ModelEnv(ens, ROBOT, 'walk', fall_head=head, member='step')
  state = env.step(env.reset_from(jnp.zeros(D), jax.random.PRNGKey(0)),
                   jnp.zeros(A))
  assert 0.0 < float(state.metrics['fall_prob']) < 1.0


def test_no_falls_no_head(model):
  ds = planted_falls(seed=0)
  ds = data_lib.Dataset(obs=ds.obs, actions=ds.actions, next_obs=ds.next_obs,
                        dones=ds.dones, terminated=np.zeros_like(ds.dones),
                        meta=ds.meta)
  with pytest.raises(ValueError, match='no fall'):
    fit_fall_head(model, ds, None, CONFIG)
