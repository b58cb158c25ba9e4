"""Tests of zsl_jax.policy: the model env, PPO in it, evaluation in MJX.

CPU sizes throughout (short episodes, few envs, a 160-step PPO budget); the
expensive objects (a self-model, a trained policy) are session fixtures, and
jax's persistent compilation cache spares reruns the MJX compiles.
"""

from __future__ import annotations

import json
import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import zsl_jax
from zsl_jax import compat
from zsl_jax import envs
from zsl_jax.policy import config as cfg_lib
from zsl_jax.policy.evaluate import evaluate, json_summary
from zsl_jax.policy.model_env import ModelEnv, initial_states
from zsl_jax.policy.train import (PolicyArtifact, as_policy, load_policy,
                                  train_policy)
from zsl_jax.selfmodel import SelfModel, SelfModelConfig

ROBOT = 'ant'
EPISODE = 20


def _model(robot: str, seed: int = 0) -> SelfModel:
  spec = envs.sensor_spec(robot)
  a = envs.make(robot).action_size
  config = SelfModelConfig(hidden_size=16, decoder_layers=(16,)).for_data(
      robot, spec.names, spec.size, a)
  return SelfModel.create(config, jax.random.PRNGKey(seed))


@pytest.fixture(scope='session')
def model():
  return _model(ROBOT)


@pytest.fixture(scope='session')
def dataset():
  # A synthetic dataset with the robot's layout: only its starts matter here,
  # and collecting real data would cost an MJX step compile.
  spec = envs.sensor_spec(ROBOT)
  e, t, d, a = 4, 10, spec.size, envs.make(ROBOT).action_size
  rng = np.random.default_rng(0)
  dones = np.zeros((e, t), bool)
  dones[:, 4] = True
  meta = {'robot': ROBOT, 'sensor_names': list(spec.names), 'action_size': a}
  return zsl_jax.data.Dataset(
      obs=rng.normal(size=(e, t, d)).astype(np.float32),
      actions=rng.uniform(-1, 1, (e, t, a)).astype(np.float32),
      next_obs=rng.normal(size=(e, t, d)).astype(np.float32), dones=dones,
      terminated=dones.copy(), meta=meta)


EVALUATORS = []  # brax's evaluator of the `trained` fixture's run


@pytest.fixture(scope='session')
def trained(model, tmp_path_factory):
  out = str(tmp_path_factory.mktemp('ppo_walk'))
  env = ModelEnv(model, ROBOT, 'walk')
  calls = []
  # Keeps brax's evaluator for test_evaluator_compiles_once.
  from brax.training import acting
  init = acting.Evaluator.__init__

  def spy(self, *args, **kwargs):
    EVALUATORS.append(self)
    init(self, *args, **kwargs)

  acting.Evaluator.__init__ = spy
  try:
    artifact, history = train_policy(
        env, cfg_lib.tiny(), progress_fn=lambda s, m: calls.append((s, m)),
        progress=True, out_dir=out)
  finally:
    acting.Evaluator.__init__ = init
  return artifact, history, calls, out


# -- the model env ------------------------------------------------------------------
def test_model_env_contract(model):
  env = ModelEnv(model, ROBOT, 'walk')
  d, a = env.observation_size, env.action_size
  assert env.backend == 'model'
  assert (d, a) == (envs.sensor_spec(ROBOT).size, envs.make(ROBOT).action_size)
  state = jax.jit(env.reset)(jax.random.PRNGKey(0))
  assert state.obs.shape == (d,) and state.reward.shape == ()
  nxt = jax.jit(env.step)(state, jnp.zeros(a))
  assert nxt.obs.shape == (d,) and nxt.reward.dtype == jnp.float32
  assert set(state.metrics) == set(nxt.metrics)
  assert jax.tree_util.tree_structure(state.pipeline_state) == \
      jax.tree_util.tree_structure(nxt.pipeline_state)
  # The reward is the task's, on (obs, action, predicted next obs).
  r, done = envs.reward_and_done(envs.get_task('walk'), env.ctx, state.obs,
                                 jnp.zeros(a), nxt.obs)
  np.testing.assert_allclose(nxt.reward, r, rtol=1e-6)
  assert float(nxt.done) == float(done)
  # The reset state is a real MJX reset draw.
  np.testing.assert_allclose(
      state.obs, jax.jit(envs.make(ROBOT).reset)(jax.random.PRNGKey(0)).obs,
      atol=1e-5)
  # vmap over envs.
  batch = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(1), 3))
  out = jax.jit(jax.vmap(env.step))(batch, jnp.zeros((3, a)))
  assert out.obs.shape == (3, d) and out.reward.shape == (3,)


def test_auto_reset_restores_hidden_state():
  from brax.envs.wrappers import training as wrappers
  # halfcheetah never falls, so only the time limit ends these episodes.
  env = ModelEnv(_model('halfcheetah'), 'halfcheetah', 'walk')
  wrapped = wrappers.wrap(env, episode_length=3)
  reset = jax.jit(wrapped.reset)
  step = jax.jit(wrapped.step)
  state = reset(jax.random.split(jax.random.PRNGKey(0), 2))
  first = state.pipeline_state
  act = jnp.ones((2, env.action_size))
  for _ in range(2):
    state = step(state, act)
  # Mid-episode the hidden state moved away from the reset's.
  moved = jax.tree_util.tree_leaves(state.pipeline_state.hidden)
  assert any(not np.allclose(m, f) for m, f in zip(
      moved, jax.tree_util.tree_leaves(first.hidden)))
  assert np.all(np.asarray(state.done) == 0)
  state = step(state, act)  # the time limit: done, and auto-reset
  assert np.all(np.asarray(state.done) == 1)
  for got, want in zip(jax.tree_util.tree_leaves(state.pipeline_state),
                       jax.tree_util.tree_leaves(first)):
    np.testing.assert_allclose(got, want)
  np.testing.assert_allclose(state.obs, state.info['first_obs'])


def test_dataset_reset(model, dataset):
  env = ModelEnv(model, ROBOT, 'jump', reset='dataset', dataset=dataset)
  starts = initial_states(dataset)
  obs = jax.jit(jax.vmap(env.reset))(
      jax.random.split(jax.random.PRNGKey(0), 8)).obs
  # Every draw is one of the dataset's fresh starts.
  assert starts.shape == (8, dataset.state_size)  # 4 row starts + 4 resets
  dist = np.abs(np.asarray(obs)[:, None] - starts[None]).max(-1).min(-1)
  assert np.all(dist < 1e-6)


def test_diverging_model_ends_episode_without_nan(model):
  bad = model.replace(params=jax.tree_util.tree_map(
      lambda x: jnp.full_like(x, jnp.nan), model.params))
  env = ModelEnv(bad, ROBOT, 'walk')
  # reset_from: no MJX reset (eager MJX is slow).
  s = env.reset_from(jnp.zeros(env.observation_size).at[-1].set(0.75))
  n = env.step(s, jnp.zeros(env.action_size))
  assert float(n.done) == 1.0 and np.isfinite(n.reward)
  assert np.all(np.isfinite(n.obs))


class _Planted:
  """A self-model whose every prediction is one given state."""

  def __init__(self, base, state):
    self.base, self.state = base, state
    self.config, self.normalizer = base.config, base.normalizer

  def init_hidden(self, shape):
    return self.base.init_hidden(shape)

  def observe(self, hidden, obs):
    return self.base.observe(hidden, obs)

  def predict(self, hidden, action):
    return self.base.predict(hidden, action)[0], self.state


def test_model_env_reads_the_velocity_frame_off_the_model(dataset):
  spec = envs.sensor_spec(ROBOT, 'heading')
  config = SelfModelConfig(hidden_size=16, decoder_layers=(16,)).for_data(
      ROBOT, spec.names, spec.size, envs.make(ROBOT).action_size)
  base = SelfModel.create(config, jax.random.PRNGKey(0))
  planted = np.zeros(spec.size, np.float32)
  planted[spec.index('z')] = 0.75
  planted[spec.index('vel_fwd')], planted[spec.index('vel_side')] = 2.0, -1.0
  env = ModelEnv(_Planted(base, jnp.asarray(planted)), ROBOT, 'walk')
  assert env.spec == spec and env.real_env.spec == spec
  assert env.real_env.robot.velocity_frame == 'heading'
  s = env.reset_from(jnp.asarray(planted))
  n = env.step(s, jnp.zeros(env.action_size))
  # The walk pays vel_fwd; the odometry runs along and across the heading.
  assert float(n.reward) == pytest.approx(2.0)
  np.testing.assert_allclose(
      [n.metrics['x_position'] - s.metrics['x_position'],
       n.metrics['y_position'] - s.metrics['y_position']],
      [2.0 * env.dt, -1.0 * env.dt], rtol=1e-5)
  # World-frame data cannot seed a heading-frame model's episodes.
  with pytest.raises(ValueError, match='reads sensors'):
    ModelEnv(base, ROBOT, 'walk', dataset=dataset, dataset_starts=0.5)


def test_evaluation_measures_in_the_policy_s_velocity_frame():
  import importlib
  from zsl_jax.policy.train import Policy
  # The module, not the package's `evaluate` function of the same name.
  evaluate_lib = importlib.import_module('zsl_jax.policy.evaluate')
  for frame, forward in (('heading', 'vel_fwd'), ('world', 'vel_x')):
    spec = envs.sensor_spec(ROBOT, frame)
    policy = Policy(params=None, apply=lambda p, o, r, d: jnp.zeros(8),
                    robot=ROBOT, task='walk', sensor_names=spec.names)
    _, env, _, _, state0 = evaluate_lib._setup(policy, ROBOT, 'walk', 2, 0)
    # The MJX env reads the frame off the policy's sensor names.
    assert env.spec == spec and env.spec.forward == forward
    assert state0.obs.shape == (2, spec.size)
  # The public helper: the same env, and a clear refusal of another robot's
  # env or of a frame the policy does not read.
  from zsl_jax.policy import env_for_policy
  assert env_for_policy(policy, ROBOT, 'walk').spec == spec
  with pytest.raises(ValueError, match='not .humanoid'):
    env_for_policy(policy, 'humanoid', 'walk')
  with pytest.raises(ValueError, match='sensor layout'):
    env_for_policy(policy, ROBOT, 'walk', velocity_frame='heading')


def test_fall_margin_narrows_the_fall_rule_in_the_model_only(model):
  from zsl_jax.policy.model_env import narrowed_fall_rule
  inf = float('inf')
  spec = envs.sensor_spec(ROBOT)
  # ant falls below z = 0.2 (pitch unbounded); the planted prediction is at
  # 0.4 m, moving forward at 1 m/s.
  state = jnp.zeros(spec.size).at[spec.index('z')].set(0.4).at[
      spec.index('vel_x')].set(1.0)
  planted = _Planted(model, state)
  start, a = state.at[spec.index('z')].set(0.55), jnp.zeros(8)
  plain = ModelEnv(planted, ROBOT, 'walk')
  strict = ModelEnv(planted, ROBOT, 'walk', fall_margin=(0.3, 0.5))
  loose = ModelEnv(planted, ROBOT, 'walk', fall_margin=(0.1, 0.5))
  assert strict.ctx.robot.healthy_z == (pytest.approx(0.5), inf)
  assert strict.ctx.robot.healthy_pitch == (-inf, inf)  # no finite edge
  assert strict.real_env.robot.healthy_z == (0.2, inf)  # the real rule stays
  steps = {name: env.step(env.reset_from(start), a) for name, env in
           (('plain', plain), ('strict', strict), ('loose', loose))}
  # The same prediction and reward everywhere; only the strict rule (edge
  # at 0.5 m) ends the episode at 0.4 m.
  for n in steps.values():
    np.testing.assert_array_equal(n.obs, state)
    assert float(n.reward) == 1.0
  assert {k: float(n.done) for k, n in steps.items()} == {
      'plain': 0.0, 'strict': 1.0, 'loose': 0.0}
  # hopper's z > 0.8, |pitch| < 1 with (0.1, 0.3): z > 0.9, |pitch| < 0.7.
  hopper = envs.get_robot('hopper')
  strict_hopper = narrowed_fall_rule(hopper, 0.1, 0.3)
  assert strict_hopper.healthy_z == (pytest.approx(0.9), inf)
  assert strict_hopper.healthy_pitch == (pytest.approx(-0.7),
                                         pytest.approx(0.7))
  assert narrowed_fall_rule(hopper, 0.0, 0.0) is hopper
  with pytest.raises(ValueError, match='no healthy pitch'):
    narrowed_fall_rule(hopper, 0.0, 1.0)
  for bad in ((-0.1, 0.0), (0.1,), ('x', 0)):
    with pytest.raises(ValueError):
      ModelEnv(model, ROBOT, 'walk', fall_margin=bad)
  # The CLI flag: HEIGHT,PITCH, passed on as a model env option.
  from zsl_jax import cli
  from zsl_jax.policy.cli import model_env_options
  parser = cli.build_parser()
  args = parser.parse_args(['train', '--model', 'm', '--task', 'walk',
                            '--fall-margin', '0.1,0.3'])
  assert model_env_options(args) == {'fall_margin': (0.1, 0.3)}
  for bad in ('0.1', '0.1,-1', 'a,b'):
    with pytest.raises(SystemExit):
      parser.parse_args(['run', '--robot', 'hopper', '--fall-margin', bad])


def test_fall_penalty_charges_the_falling_step_only(model):
  from zsl_jax import cli
  from zsl_jax.policy.cli import model_env_options
  spec = envs.sensor_spec(ROBOT)
  a = jnp.zeros(8)

  def reward_done(z, **options):
    # Every prediction at height z, moving forward at 1 m/s.
    state = jnp.zeros(spec.size).at[spec.index('z')].set(z).at[
        spec.index('vel_x')].set(1.0)
    env = ModelEnv(_Planted(model, state), ROBOT, 'walk', **options)
    n = env.step(env.reset_from(state.at[spec.index('z')].set(0.55)), a)
    return float(n.reward), float(n.done)

  # ant falls below z = 0.2: at 0.1 the step ends the episode and costs 5
  # more; upright, the cost is never charged.
  assert reward_done(0.1) == (1.0, 1.0)
  assert reward_done(0.1, fall_penalty=5.0) == (-4.0, 1.0)
  assert reward_done(0.4, fall_penalty=5.0) == (1.0, 0.0)
  # The fall rule is the model's: a margin that makes 0.4 m a fall charges
  # it there.
  assert reward_done(0.4, fall_penalty=5.0, fall_margin=(0.3, 0.0)) == (
      -4.0, 1.0)
  with pytest.raises(ValueError, match='fall_penalty'):
    ModelEnv(model, ROBOT, 'walk', fall_penalty=-1.0)
  args = cli.build_parser().parse_args(['train', '--model', 'm', '--task',
                                        'walk', '--fall-penalty', '20'])
  assert model_env_options(args) == {'fall_penalty': 20.0}


# -- bad input -----------------------------------------------------------------------
def test_bad_inputs(model, dataset):
  with pytest.raises(ValueError, match='robot'):
    ModelEnv(model, 'hopper', 'walk')
  with pytest.raises(ValueError, match='unknown task'):
    ModelEnv(model, ROBOT, 'fly')
  with pytest.raises(ValueError, match='reset'):
    ModelEnv(model, ROBOT, 'walk', reset='somewhere')
  with pytest.raises(ValueError, match='dataset'):
    ModelEnv(model, ROBOT, 'walk', reset='dataset')
  hopper_data = dataset.select(np.arange(2))
  hopper_data = type(hopper_data)(
      hopper_data.obs, hopper_data.actions, hopper_data.next_obs,
      hopper_data.dones, hopper_data.terminated,
      dict(hopper_data.meta, robot='hopper'))
  with pytest.raises(ValueError, match='hopper'):
    ModelEnv(model, ROBOT, 'walk', reset='dataset', dataset=hopper_data)
  # Same robot name, another sensor layout.
  odd = model.replace(config=model.config.__class__(
      **dict(model.config.to_dict(),
             sensor_names=tuple(reversed(model.config.sensor_names)))))
  with pytest.raises(ValueError, match='sensors'):
    ModelEnv(odd, ROBOT, 'walk')
  with pytest.raises(ValueError, match='unknown robot'):
    cfg_lib.ppo_config('robot_x')
  with pytest.raises(ValueError, match='unknown PPO'):
    cfg_lib.ppo_config(ROBOT, num_env=3)
  with pytest.raises(ValueError, match='multiple of num_envs'):
    cfg_lib.tiny(num_envs=3)


def test_replay_error_on_planted_trajectories(model):
  """The model's own open loop replays with no error; a planted offset of
  one normalised std in one dimension at step 10 shows there, and only there."""
  from zsl_jax.policy.evaluate import replay_error
  names = envs.sensor_spec(ROBOT).names
  E, T, D = 3, 12, len(names)
  norm = model.normalizer  # start states of the data's scale (no physics)
  s0 = norm.mean + norm.std * jax.random.normal(jax.random.PRNGKey(1), (E, D))
  acts = jax.random.uniform(jax.random.PRNGKey(2),
                            (E, T, model.config.action_size), minval=-1,
                            maxval=1)
  obs = np.concatenate([np.asarray(s0)[:, None],
                        np.asarray(jax.jit(model.imagine)(s0, acts))], axis=1)
  alive = np.ones((E, T), bool)
  alive[2, 5:] = False        # one episode ended at step 5
  out = replay_error(model, {'obs': obs, 'actions': acts, 'alive': alive},
                     names)
  assert out['horizons'] == [1, 10]
  assert out['episodes'] == {'1': 3, '10': 2}
  assert max(out['mse'].values()) < 1e-8
  v = out['forward_velocity']
  assert v['name'] == 'vel_x'
  assert v['replay_mean'] == pytest.approx(v['real_mean'], abs=1e-5)
  # The real robot 0.5 m/s faster on every step: the replay stays where it was.
  faster = obs.copy()
  faster[:, 1:, names.index('vel_x')] += 0.5
  w = replay_error(model, {'obs': faster, 'actions': acts, 'alive': alive},
                   names)['forward_velocity']
  assert w['real_mean'] == pytest.approx(v['real_mean'] + 0.5, abs=1e-5)
  assert w['replay_mean'] == pytest.approx(v['replay_mean'], abs=1e-5)
  j = names.index('z')
  planted = obs.copy()
  planted[:, 10, j] += np.asarray(model.normalizer.std)[j]
  out = replay_error(model, {'obs': planted, 'actions': acts,
                             'alive': alive}, names)
  assert out['mse']['10'] == pytest.approx(1.0 / D, rel=1e-3)
  assert out['mse']['1'] < 1e-8
  assert list(out['worst_dims_10'])[0] == 'z'


def test_configs():
  for robot in envs.ROBOTS:
    c = cfg_lib.ppo_config(robot)
    assert c.policy_hidden == (64, 64)  # the paper's policy
    assert c.episode_length == envs.get_robot(robot).episode_length
  c = cfg_lib.ppo_config('ant', num_timesteps=5)
  assert c.num_timesteps == 5
  assert cfg_lib.PPOConfig.from_json(json.loads(json.dumps(c.to_json()))) == c
  with pytest.raises(dataclasses_error()):
    c.num_envs = 3  # frozen


def test_ppo_overrides_from_the_cli():
  from zsl_jax import cli
  from zsl_jax.policy.cli import _ppo_config
  assert cfg_lib.parse_overrides(
      ['episode_length=100', 'policy_hidden=128,128', 'learning_rate=1e-3',
       'deterministic_eval=false', 'max_grad_norm=none', 'activation=tanh']
  ) == {'episode_length': 100, 'policy_hidden': (128, 128),
        'learning_rate': 1e-3, 'deterministic_eval': False,
        'max_grad_norm': None, 'activation': 'tanh'}
  for bad, match in (('num_envs', 'KEY=VALUE'), ('num_env=3', 'unknown'),
                     ('num_envs=0.5', 'num_envs'), ('seed=none', 'seed'),
                     ('normalize_observations=maybe', 'normalize')):
    with pytest.raises(ValueError, match=match):
      cfg_lib.parse_overrides([bad])
  args = cli.build_parser().parse_args(
      ['train', '--model', 'm', '--task', 'walk', '--steps', '5000',
       '--ppo', 'episode_length=50', '--ppo', 'num_envs=64'])
  c = _ppo_config('ant', args, backend='gpu')
  assert (c.num_timesteps, c.episode_length, c.num_envs) == (5000, 50, 64)
  assert c.batch_size == cfg_lib.ppo_config('ant').batch_size  # the rest kept
  args = cli.build_parser().parse_args(
      ['run', '--robot', 'ant', '--ppo', 'num_envs=3'])
  with pytest.raises(ValueError, match='multiple of num_envs'):
    _ppo_config('ant', args, backend='gpu')
  # The preset follows the machine unless asked; --tiny is --preset tiny.
  from zsl_jax.policy.cli import pipeline_sizes, preset_of
  parser = cli.build_parser()
  run = lambda *a: parser.parse_args(['run', '--robot', 'ant', *a])  # noqa
  assert preset_of(run(), 'cpu') == 'cpu-small'
  assert preset_of(run(), 'gpu') == 'paper'
  assert preset_of(run('--preset', 'paper'), 'cpu') == 'paper'
  assert preset_of(run('--tiny'), 'gpu') == 'tiny'
  with pytest.raises(ValueError, match='disagree'):
    preset_of(run('--tiny', '--preset', 'paper'), 'cpu')
  assert _ppo_config('ant', run('--preset', 'paper'), backend='cpu') == \
      cfg_lib.ppo_config('ant')
  assert _ppo_config('ant', run('--preset', 'cpu-small'), backend='gpu') == \
      cfg_lib.small('ant')
  paper = pipeline_sizes('ant', preset='paper')
  assert paper == pipeline_sizes('ant', backend='gpu')
  assert (paper.preset, paper.data_steps) == ('paper', 105_000)
  assert pipeline_sizes('ant', backend='cpu').preset == 'cpu-small'
  with pytest.raises(ValueError, match='unknown preset'):
    pipeline_sizes('ant', preset='huge')
  # zsl run's random data: the paper's independent actions unless asked.
  parser = cli.build_parser()
  assert parser.parse_args(['run', '--robot', 'ant']).action_correlation == 0
  assert parser.parse_args(['run', '--robot', 'ant', '--action-correlation',
                            '0.9']).action_correlation == 0.9
  assert parser.parse_args(['run', '--robot', 'ant', '--action-correlation',
                            '0,0.9']).action_correlation == (0.0, 0.9)
  with pytest.raises(SystemExit):
    parser.parse_args(['run', '--robot', 'ant', '--action-correlation', '1'])


def dataclasses_error():
  import dataclasses
  return dataclasses.FrozenInstanceError


# -- PPO -----------------------------------------------------------------------------
def test_ppo_on_model_env(trained):
  artifact, history, calls, out = trained
  assert [h['step'] for h in history] == [0, 160]
  assert [s for s, _ in calls] == [0, 160]
  last = history[-1]
  assert np.isfinite(last['eval/episode_reward'])
  assert last['sps'] > 0 and 'training/policy_loss' in last
  assert artifact.meta['trained_in'] == 'model'
  assert artifact.robot == ROBOT and artifact.task == 'walk'
  assert os.path.exists(os.path.join(out, 'policy', 'policy.json'))
  assert json.load(open(os.path.join(out, 'history.json')))[-1]['step'] == 160
  # brax's per-evaluation checkpoints, for resuming.
  assert sorted(os.listdir(os.path.join(out, 'checkpoints')))


def test_policy_save_load_round_trip(trained, tmp_path):
  artifact, _, _, out = trained
  path = artifact.save(str(tmp_path / 'copy'))
  # A saved policy, the training folder's final one, and the training folder
  # itself (README: zsl eval --policy runs/ant/policy_walk).
  for p in (path, os.path.join(out, 'policy'), out):
    loaded = load_policy(p)
    assert loaded.robot == ROBOT and loaded.task == 'walk'
    obs = jax.random.normal(jax.random.PRNGKey(0), (5, artifact.network[
        'observation_size']))
    key = jax.random.PRNGKey(1)
    a0 = artifact.policy()(obs, key)
    a1 = jax.jit(loaded)(obs, key)
    assert a1.shape == (5, artifact.network['action_size'])
    np.testing.assert_allclose(a0, a1, atol=1e-6)
    assert np.all(np.abs(np.asarray(a1)) <= 1.0)
  # Stochastic option: samples differ by key, stay in [-1, 1].
  stoch = PolicyArtifact.load(path).policy(deterministic=False)
  b0, b1 = stoch(obs, jax.random.PRNGKey(2)), stoch(obs, jax.random.PRNGKey(3))
  assert not np.allclose(b0, b1) and np.all(np.abs(np.asarray(b0)) <= 1.0)
  with pytest.raises(FileNotFoundError):
    load_policy(str(tmp_path / 'nothing'))
  # as_policy: what evaluate and data.collect accept, one Policy from each.
  for p in (path, artifact, loaded):
    np.testing.assert_allclose(as_policy(p)(obs, key), a0, atol=1e-6)
  with pytest.raises(TypeError, match='expected a Policy'):
    as_policy(artifact.params)


def test_policy_evaluates_in_mjx(trained, model):
  artifact, *_ = trained
  res = evaluate(artifact, ROBOT, 'walk', episodes=4, seed=0,
                 episode_length=EPISODE, self_model=model,
                 others={'again': artifact})
  summary = json_summary(res)
  json.dumps(summary)
  # Another policy runs from the same starts under the same rule: here the
  # policy itself, so the figures are the policy's to the bit.
  assert summary['others']['again'] == dict(summary['policy'],
                                            policy_task='walk')
  np.testing.assert_array_equal(res['arrays']['again']['z'],
                                res['arrays']['policy']['z'])
  # Policies of one network share their inference function (so the rollout).
  assert artifact.policy().apply is artifact.policy(False).apply
  with pytest.raises(ValueError, match="'random' names one of"):
    evaluate(artifact, ROBOT, 'walk', episodes=2, episode_length=5,
             others={'random': artifact})
  for label in ('policy', 'random', 'model'):
    s = summary[label]
    assert set(s) >= {'return_mean', 'distance_mean', 'height_mean',
                      'height_max', 'length_mean'}
    assert all(np.isfinite(v) for v in s.values())
    assert s['height_max'] >= s['height_mean'] > 0
    arr = res['arrays'][label]
    assert arr['xy'].shape == (4, EPISODE + 1, 2)
    assert arr['z'].shape == arr['z_full'].shape == (4, EPISODE + 1)
    assert arr['alive'].shape == (4, EPISODE)
  # In the model, walk's return is exactly the dead-reckoned x distance over
  # dt. (In MJX only roughly: vel_x is sampled once per control step, the
  # base moves over n_frames physics steps.)
  dt = envs.make(ROBOT).dt
  np.testing.assert_allclose(summary['model']['return_mean'] * dt,
                             summary['model']['distance_mean'], rtol=1e-3,
                             atol=1e-4)
  assert summary['transfer_gap'] == pytest.approx(
      summary['model']['return_mean'] - summary['policy']['return_mean'])
  replay = summary['replay']
  assert replay['horizons'] == [1, 10] and replay['mse']['1'] >= 0
  # Rewards stop after done.
  for arr in res['arrays'].values():
    assert np.all(arr['rewards'][~arr['alive']] == 0)
  # A policy evaluated on another robot.
  with pytest.raises(ValueError, match="policy is of robot 'ant'"):
    evaluate(artifact, 'hopper', 'walk', episodes=2, episode_length=5)
  with pytest.raises(ValueError, match='unknown task'):
    evaluate(artifact, ROBOT, 'fly', episodes=2, episode_length=5)


def test_plots(trained, tmp_path):
  from zsl_jax.policy import plots
  artifact, history, *_ = trained
  t = EPISODE + 1
  fake = {'xy': np.cumsum(np.ones((2, t, 2)), 1), 'z': np.ones((2, t)),
          'alive': np.ones((2, t - 1), bool)}
  res = {'walk': {'arrays': {'policy': fake, 'random': fake}}}
  for path in (plots.plot_learning_curves({'walk': history},
                                          str(tmp_path / 'lc.png')),
               plots.plot_paths(res, str(tmp_path / 'paths.png')),
               plots.plot_z({'walk': fake, 'random': fake},
                            str(tmp_path / 'z.png'), dt=0.05),
               plots.plot_z({'walk': dict(fake, z_full=fake['z'])},
                            str(tmp_path / 'zf.png'), full=True)):
    assert os.path.getsize(path) > 1000


def test_custom_task_trains_without_new_data(model):
  def stand_tall(ctx, state, action, next_state):
    del state, action
    z = next_state[ctx.spec.index('z')]
    return z - ctx.robot.standing_height, jnp.zeros((), bool)

  envs.register_task('test_stand_tall', stand_tall, overwrite=True)
  env = ModelEnv(model, ROBOT, 'test_stand_tall')  # the same model, no data
  # Fresh resets between evaluations (brax's pmap reset path) as well.
  artifact, history = train_policy(
      env, cfg_lib.tiny(num_evals=2, num_resets_per_eval=1))
  assert artifact.task == 'test_stand_tall'
  assert [h['step'] for h in history] == [0, 160]
  assert np.isfinite(history[-1]['eval/episode_reward'])


def test_resume(trained, model):
  _, _, _, out = trained
  env = ModelEnv(model, ROBOT, 'walk')
  steps = []
  artifact, history = train_policy(
      env, cfg_lib.tiny(num_timesteps=320, num_evals=1),
      progress_fn=lambda s, m: steps.append(s), out_dir=out, resume=True)
  # Picks up at the checkpoint's 160 steps and counts on from there.
  assert artifact.meta['resumed_from_step'] == 160
  assert steps[-1] >= 320
  # Checkpoints are numbered by total steps, the earlier one kept.
  names = sorted(os.listdir(os.path.join(out, 'checkpoints')))
  assert names[0] == f'{160:012d}' and int(names[-1]) >= 320
  with pytest.raises(ValueError, match='out_dir'):
    train_policy(env, cfg_lib.tiny(), resume=True)


# -- the compat shim -------------------------------------------------------------
def test_compat_device_put_replicated():
  devices = jax.local_devices()
  tree = {'a': jnp.arange(3.0), 'b': (jnp.ones((2, 2)), 5)}
  out = compat.device_put_replicated(tree, devices)
  n = len(devices)
  assert out['a'].shape == (n, 3) and out['b'][0].shape == (n, 2, 2)
  assert out['b'][1].shape == (n,)
  assert out['a'].sharding.device_set == set(devices)
  np.testing.assert_allclose(out['a'][0], tree['a'])
  # The sharding a pmap over brax's axis gives its outputs: a jitted
  # consumer of both (brax's evaluator) then compiles once, not twice.
  y = jax.pmap(lambda v: 2 * v, axis_name='i')(out['a'])
  assert out['a'].sharding == y.sharding
  f = jax.jit(lambda v: v + 1)
  f(out['a'][0]), f(y[0])
  assert f._cache_size() == 1
  # Installed on import where jax lacks it (brax PPO's tests above use it).
  assert hasattr(jax, 'device_put_replicated')
  with pytest.raises(ValueError):
    compat.device_put_replicated(tree, [])


def test_evaluator_compiles_once(trained):
  # brax's evaluation rollout, run at steps 0 and at the end, compiles once:
  # without compat.install_steady_evaluator its first call's inputs (a
  # donated state on one device, a weakly typed normaliser constant) gave
  # it a second program.
  assert len(EVALUATORS) == 1 and len(trained[1]) == 2
  assert EVALUATORS[0]._generate_eval_unroll._cache_size() == 1
  assert compat.install_steady_evaluator() is False  # installed, once


def test_cli_bad_inputs(trained, capsys):
  from zsl_jax import cli
  _, _, _, out = trained
  # A policy evaluated on another robot: one clear line, exit status 2.
  rc = cli.main(['eval', '--policy', os.path.join(out, 'policy'), '--robot',
                 'hopper', '--task', 'walk', '--episodes', '2',
                 '--episode-length', '5'])
  assert rc == 2 and "policy is of robot 'ant'" in capsys.readouterr().err
  with pytest.raises(SystemExit):
    cli.main(['run', '--robot', ROBOT, '--tasks', 'walk,fly', '--tiny'])
  assert 'unknown task' in capsys.readouterr().err
  rc = cli.main(['train', '--model', '/nonexistent/model', '--task', 'walk'])
  assert rc == 2
  # Disagreement options need an ensemble; the single-model ones do not.
  rc = cli.main(['run', '--robot', ROBOT, '--tiny', '--out', '/nonexistent/r',
                 '--disagreement-penalty', '1.0', '--fall-margin', '0.1,0.3'])
  err = capsys.readouterr().err
  assert rc == 2 and 'disagreement_penalty need an ensemble' in err
  assert 'fall_margin' not in err


def test_zsl_run_data_file(dataset, tmp_path, capsys):
  # zsl run --data: the file's tuples instead of a collection, so that the
  # runs compared see the same data; flags that would shape a collection
  # are refused rather than silently ignored.
  from zsl_jax import cli
  from zsl_jax.policy.cli import pipeline_data, pipeline_sizes
  path = dataset.save(str(tmp_path / 'ant.npz'))
  parser = cli.build_parser()
  run = lambda *a: parser.parse_args(  # noqa
      ['run', '--robot', ROBOT, '--tiny', '--data', path, *a])
  sizes, out = pipeline_sizes(ROBOT, preset='tiny'), str(tmp_path / 'run')
  ds, entry = pipeline_data(run(), sizes, out, progress=False)
  assert ds.fingerprint() == dataset.fingerprint() == entry['fingerprint']
  assert entry['path'] == os.path.abspath(path) and not entry['collected']
  assert (entry['num_tuples'], entry['velocity_frame']) == (40, 'world')
  assert not os.path.exists(os.path.join(out, 'data.npz'))  # not copied
  assert pipeline_data(run('--velocity-frame', 'world'), sizes, out,
                       progress=False)[1]['fingerprint'] == entry['fingerprint']
  for flags in (['--data-steps', '100'], ['--action-correlation', '0.5'],
                ['--velocity-frame', 'heading']):
    with pytest.raises(ValueError, match=' '.join(flags[:1])):
      pipeline_data(run(*flags), sizes, out, progress=False)
  # Another robot's data: one clear line and exit status 2, before any fit.
  rc = cli.main(['run', '--robot', 'hopper', '--tiny', '--data', path,
                 '--out', out, '--no-progress'])
  assert rc == 2 and 'holds ant data, not hopper' in capsys.readouterr().err


def test_cli_collect_with_the_policy_then_merge(trained, dataset, tmp_path,
                                                capsys):
  # MBPO's data: the trained policy drives the real robot, and its rows join
  # a dataset of as many steps per row for a refit.
  from zsl_jax import cli
  _, _, _, out = trained
  pol = str(tmp_path / 'policy.npz')
  argv = ['collect', '--robot', ROBOT, '--steps', '40', '--envs', '4',
          '--episode-length', '5', '--policy', out, '--out', pol,
          '--no-progress']
  assert cli.main(argv) == 0
  ds = zsl_jax.data.load(pol)
  assert ds.obs.shape[:2] == (4, 10) and ds.dones[:, 4].all()
  assert ds.meta['actions'] == 'policy (walk, sampled)'
  assert ds.meta['policy']['path'] == out
  assert np.abs(ds.actions).max() <= 1.0 and ds.actions.std() > 0
  # The stochastic policy's draws: a row's actions differ from the same
  # policy's mean actions at the states it was in.
  mean = trained[0].policy()(jnp.asarray(ds.obs), jax.random.PRNGKey(0))
  assert not np.allclose(ds.actions, np.asarray(mean), atol=1e-3)
  rnd = dataset.save(str(tmp_path / 'random.npz'))
  merged = str(tmp_path / 'merged.npz')
  capsys.readouterr()
  assert cli.main(['merge', rnd, pol, '--out', merged]) == 0
  assert f'{ROBOT}: 80 transitions in 8 rows (4 + 4) x 10 steps' in \
      capsys.readouterr().out
  both = zsl_jax.data.load(merged, robot=ROBOT)
  np.testing.assert_array_equal(both.actions[4:], ds.actions)
  assert [p['num_envs'] for p in both.meta['parts']] == [4, 4]
  # Another robot's collection is refused before any compile.
  assert cli.main(argv[:2] + ['hopper'] + argv[3:-3] + [
      '--out', str(tmp_path / 'h.npz'), '--no-progress']) == 2
  assert "robot 'ant', not 'hopper'" in capsys.readouterr().err


def test_cli_train_then_eval(model, tmp_path, capsys):
  from zsl_jax import cli
  # As the README runs them (zsl fit --out runs/ant/model): train writes
  # policy_TASK beside the model folder, and eval takes that folder.
  model.save(str(tmp_path / 'model'))
  model_dir = str(tmp_path / 'model')
  out = str(tmp_path / 'policy_jump')
  assert cli.main(['train', '--model', model_dir, '--task', 'jump', '--tiny',
                   '--no-progress']) == 0
  assert os.path.join(out, 'policy') in capsys.readouterr().out
  report = str(tmp_path / 'eval.json')
  assert cli.main(['eval', '--policy', out, '--robot',
                   ROBOT, '--task', 'jump', '--episodes', '2',
                   '--episode-length', str(EPISODE), '--model', model_dir,
                   '--out', report]) == 0
  res = json.load(open(report))
  assert res['task'] == 'jump' and 'transfer_gap' in res
  # A fall head file: train and eval read it (the forecast falls too).
  from zsl_jax.selfmodel.fall_head import FallHead, feature_size
  f = feature_size(model)
  head = str(tmp_path / 'fall_head.npz')
  FallHead(w=jnp.zeros(f), b=jnp.asarray(30.0), mean=jnp.zeros(f),
           std=jnp.ones(f)).save(head)
  assert cli.main(['train', '--model', model_dir, '--task', 'jump', '--tiny',
                   '--no-progress', '--fall-head', head, '--out',
                   str(tmp_path / 'policy_fall')]) == 0
  capsys.readouterr()
  assert cli.main(['eval', '--policy', out, '--robot', ROBOT, '--task',
                   'jump', '--episodes', '2', '--episode-length',
                   str(EPISODE), '--model', model_dir, '--fall-head', head,
                   '--out', report]) == 0
  res = json.load(open(report))
  assert res['model_env_options']['fall_head']['fall_head'] is True
  # p ~ 1: every forecast episode falls at its first step.
  assert res['model']['length_mean'] == 1.0
  # A missing head with no data to fit it on: one clear line.
  assert cli.main(['train', '--model', model_dir, '--task', 'jump', '--tiny',
                   '--fall-head', str(tmp_path / 'none.npz')]) == 2
  assert 'pass --data' in capsys.readouterr().err
  # A model paired with another robot.
  assert cli.main(['train', '--model', model_dir, '--robot', 'hopper',
                   '--task', 'walk', '--tiny', '--out', out]) == 2
  assert 'not \'hopper\'' in capsys.readouterr().err
