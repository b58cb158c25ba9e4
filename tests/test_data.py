"""Random-rollout datasets: collection, windows, split, files, bad input."""

import json
import os

import numpy as np
import pytest

from zsl_jax import cli, data, envs

# Short episodes force resets inside the data.
EPISODE = 7


@pytest.fixture(scope='module')
def hopper_data():
  # Default block and reset stretch: `zsl collect` below compiles the same
  # program, so the CPU compiles it once (persistent cache).
  return data.collect('hopper', 240, num_envs=4, seed=3,
                      episode_length=EPISODE)


def test_collect_shapes_and_metadata(hopper_data):
  ds = hopper_data
  spec = envs.sensor_spec('hopper')
  assert ds.obs.shape == (4, 60, spec.size) and ds.next_obs.shape == ds.obs.shape
  assert ds.actions.shape == (4, 60, 3) and ds.dones.shape == (4, 60)
  assert ds.obs.dtype == np.float32 and ds.dones.dtype == bool
  assert np.isfinite(ds.obs).all() and np.isfinite(ds.next_obs).all()
  assert np.abs(ds.actions).max() <= 1.0 and ds.actions.std() > 0.3
  assert ds.meta['robot'] == 'hopper' and ds.sensor_names == spec.names
  assert ds.meta['seed'] == 3 and ds.num_tuples == 240
  assert ds.meta['versions']['mujoco-mjx'] != 'not installed'
  s, a, s2 = ds.tuples()
  assert s.shape == (240, spec.size) and a.shape == (240, 3)


def test_random_actions_are_uniform_with_the_asked_memory():
  import jax
  key = jax.random.PRNGKey(0)
  noise = data.initial_action_noise(None, 2, 3)
  # rho = 0 is the paper's draw, bit for bit.
  a, _ = data.random_actions(key, noise, 0.0)
  np.testing.assert_array_equal(
      a, jax.random.uniform(key, (2, 3), minval=-1.0, maxval=1.0))
  rho, steps = 0.9, 4000
  z = data.initial_action_noise(jax.random.PRNGKey(1), 64, 3, rho)

  def body(z, k):
    a, z = data.random_actions(k, z, rho)
    return z, a

  _, acts = jax.lax.scan(body, z, jax.random.split(key, steps))
  acts = np.asarray(acts)  # [T, E, A]
  assert np.abs(acts).max() <= 1.0
  # Uniform on [-1, 1]: mean 0, variance 1/3, a flat histogram.
  assert abs(acts.mean()) < 0.02 and abs(acts.var() - 1 / 3) < 0.01
  hist, _ = np.histogram(acts, bins=10, range=(-1, 1))
  assert np.abs(hist / acts.size - 0.1).max() < 0.01
  # Lag-1 correlation of the copula: (6 / pi) arcsin(rho / 2) = 0.891.
  lag1 = np.mean(acts[1:] * acts[:-1]) / acts.var()
  assert abs(lag1 - 6 / np.pi * np.arcsin(rho / 2)) < 0.02
  with pytest.raises(ValueError, match='action_correlation'):
    data.initial_action_noise(key, 2, 3, 1.0)
  # A list is dealt out over the envs; a rho-0 env draws independently.
  np.testing.assert_array_equal(data.env_correlations((0, 0.9), 5),
                                np.float32([0, 0.9, 0, 0.9, 0]))
  rhos = data.env_correlations((0, 0.9), 64)
  _, acts = jax.lax.scan(lambda z, k: data.random_actions(k, z, rhos)[::-1],
                         z, jax.random.split(key, steps))
  acts = np.asarray(acts)
  lag1 = np.mean(acts[1:] * acts[:-1], axis=(0, 2)) / acts.var(axis=(0, 2))
  assert np.abs(lag1[0::2]).max() < 0.1 and lag1[1::2].min() > 0.8
  assert abs(acts.var() - 1 / 3) < 0.01


def test_collect_with_correlated_actions():
  ds = data.collect('hopper', 240, num_envs=4, seed=3, episode_length=EPISODE,
                    action_correlation=[0.9])
  a = ds.actions
  assert ds.meta['action_correlation'] == [0.9]
  assert np.abs(a).max() <= 1.0 and np.isfinite(ds.obs).all()
  lag1 = np.mean(a[:, 1:] * a[:, :-1]) / a.var()
  assert lag1 > 0.7  # independent draws give ~0


def test_collect_with_a_policy_acts_on_each_state():
  import jax.numpy as jnp
  from zsl_jax.policy.train import Policy
  names = envs.sensor_spec('hopper').names
  # Sampled actions (deterministic=False) are a function of the state the
  # env is in; the mean (True) would be zeros.
  apply = lambda params, obs, rng, det: jnp.where(  # noqa: E731
      det, 0.0, jnp.tanh(params * obs[:3]))
  policy = Policy(params=jnp.float32(2.0), apply=apply, robot='hopper',
                  task='walk', sensor_names=names)
  ds = data.collect('hopper', 240, num_envs=4, seed=3, episode_length=EPISODE,
                    policy=policy)
  np.testing.assert_allclose(ds.actions, np.tanh(2.0 * ds.obs[..., :3]),
                             atol=1e-6)
  assert ds.meta['actions'] == 'policy (walk, sampled)'
  assert ds.meta['policy'] == {'task': 'walk', 'path': None}
  assert ds.dones.any(axis=1).all()  # still reset at the time limit
  other = Policy(params=jnp.float32(1.0), apply=apply, robot='ant',
                 task='walk', sensor_names=names)
  with pytest.raises(ValueError, match="robot 'ant', not 'hopper'"):
    data.collect('hopper', 40, num_envs=2, policy=other)
  with pytest.raises(ValueError, match='random actions'):
    data.collect('hopper', 40, num_envs=2, policy=policy,
                 action_correlation=0.5)


def test_concatenate_stacks_rows_and_refuses_mismatches(hopper_data):
  ds = hopper_data
  both = data.concatenate([ds, ds.select(np.array([2, 0]))])
  assert both.num_envs == 6 and both.num_tuples == 360
  np.testing.assert_array_equal(both.obs[4], ds.obs[2])
  np.testing.assert_array_equal(both.dones[:4], ds.dones)
  assert [p['num_envs'] for p in both.meta['parts']] == [4, 2]
  assert both.meta['parts'][0]['fingerprint'] == ds.fingerprint()
  assert both.meta['num_tuples'] == 360 and 'part' not in both.meta
  again = data.concatenate([both, ds])  # a loop's second round
  assert [p['num_envs'] for p in again.meta['parts']] == [4, 2, 4]
  # Windows never join two parts: each row stays one stream.
  assert len(both.window_starts(20)) == (len(ds.window_starts(20)) + sum(
      (ds.window_starts(20)[:, 0] == r).sum() for r in (2, 0)))
  train, val = both.split(num_val_envs=1)
  assert train.num_envs == 5 and val.num_envs == 1
  short = data.Dataset(*(getattr(ds, k)[:, :30] for k in data._ARRAYS),
                       meta=ds.meta)
  with pytest.raises(ValueError, match='steps per row 30'):
    data.concatenate([ds, short])
  fast = data.Dataset(*(getattr(ds, k) for k in data._ARRAYS),
                      meta=dict(ds.meta, dt=2 * ds.meta['dt']))
  with pytest.raises(ValueError, match='dt'):
    data.concatenate([ds, fast])
  with pytest.raises(ValueError, match='at least one'):
    data.concatenate([])


def test_auto_reset_and_stream_continuity(hopper_data):
  ds = hopper_data
  # Episodes end at the time limit (or earlier, by a fall).
  assert ds.dones.any(axis=1).all()
  gaps = [np.diff(np.flatnonzero(row)) for row in ds.dones]
  assert max(g.max() for g in gaps if len(g)) <= EPISODE
  # Within an episode, the next state is the following row entry ...
  cont = ~ds.dones[:, :-1]
  np.testing.assert_array_equal(ds.obs[:, 1:][cont], ds.next_obs[:, :-1][cont])
  # ... and after an end, the next entry is a fresh reset near standing.
  z = ds.obs[:, 1:, envs.sensor_spec('hopper').index('z')][ds.dones[:, :-1]]
  assert np.all(np.abs(z - envs.get_robot('hopper').standing_height) < 0.02)


def test_windows_never_cross_a_reset(hopper_data):
  ds = hopper_data
  for n in (1, 3, EPISODE):
    starts = ds.window_starts(n)
    assert len(starts)
    for e, t in starts:
      assert not ds.dones[e, t:t + n - 1].any()  # last step may end it
    s0, acts, targets = ds.windows(starts, n)
    e, t = starts[-1]
    np.testing.assert_array_equal(s0[-1], ds.obs[e, t])
    np.testing.assert_array_equal(acts[-1], ds.actions[e, t:t + n])
    np.testing.assert_array_equal(targets[-1], ds.next_obs[e, t:t + n])
  # Longer than any episode: no window at all.
  assert len(ds.window_starts(EPISODE + 1)) == 0


def test_window_starts_on_hand_made_resets():
  dones = np.zeros((2, 10), bool)
  dones[0, 3] = True  # episode 0..3, then 4..9
  ds = data.Dataset(obs=np.zeros((2, 10, 1), np.float32),
                    actions=np.zeros((2, 10, 1), np.float32),
                    next_obs=np.zeros((2, 10, 1), np.float32), dones=dones,
                    terminated=dones.copy(), meta={})
  starts = {tuple(x) for x in ds.window_starts(4)}
  row0 = {t for e, t in starts if e == 0}
  assert row0 == {0, 4, 5, 6}
  assert {t for e, t in starts if e == 1} == set(range(7))
  mask = np.asarray(data.window_mask(dones, np.array([[0, 2], [1, 0]]), 4))
  np.testing.assert_array_equal(mask, [[1, 1, 0, 0], [1, 1, 1, 1]])


def test_split_is_by_trajectory(hopper_data):
  train, val = hopper_data.split(num_val_envs=1, seed=0)
  assert train.num_envs == 3 and val.num_envs == 1
  assert train.meta['part'] == 'train' and val.meta['num_tuples'] == 60
  rows = [next(i for i in range(4) if np.array_equal(hopper_data.obs[i], r))
          for r in np.concatenate([train.obs, val.obs])]
  assert sorted(rows) == [0, 1, 2, 3]
  with pytest.raises(ValueError, match='num_val_envs'):
    hopper_data.split(num_val_envs=4)


def test_same_seed_same_data(hopper_data):
  again = data.collect('hopper', 240, num_envs=4, seed=3,
                       episode_length=EPISODE)
  for k in ('obs', 'actions', 'next_obs', 'dones'):
    np.testing.assert_array_equal(getattr(again, k), getattr(hopper_data, k))
  other = data.collect('hopper', 240, num_envs=4, seed=4,
                       episode_length=EPISODE)
  assert not np.array_equal(other.actions, hopper_data.actions)


def test_save_load_round_trip_is_exact(hopper_data, tmp_path):
  path = hopper_data.save(str(tmp_path / 'hopper'))
  assert path.endswith('.npz')
  back = data.load(path, robot='hopper')
  for k in ('obs', 'actions', 'next_obs', 'dones', 'terminated'):
    np.testing.assert_array_equal(getattr(back, k), getattr(hopper_data, k))
    assert getattr(back, k).dtype == getattr(hopper_data, k).dtype
  assert back.meta['seed'] == 3 and back.fingerprint() == hopper_data.fingerprint()
  with np.load(path, allow_pickle=False) as f:  # no pickle needed
    assert json.loads(str(f['meta']))['robot'] == 'hopper'
  with pytest.raises(FileExistsError, match='--force'):
    hopper_data.save(path)
  hopper_data.save(path, force=True)


def test_bad_files_give_clear_errors(hopper_data, tmp_path):
  path = hopper_data.save(str(tmp_path / 'good.npz'))
  blob = open(path, 'rb').read()
  truncated = tmp_path / 'truncated.npz'
  truncated.write_bytes(blob[:len(blob) // 2])
  with pytest.raises(ValueError, match='truncated or corrupt'):
    data.load(str(truncated))
  with pytest.raises(ValueError, match='holds hopper data, not ant'):
    data.load(path, robot='ant')
  with pytest.raises(FileNotFoundError):
    data.load(str(tmp_path / 'missing.npz'))
  # A file whose sensor layout is not the robot's.
  renamed = data.Dataset(
      **{k: getattr(hopper_data, k) for k in
         ('obs', 'actions', 'next_obs', 'dones', 'terminated')},
      meta=dict(hopper_data.meta,
                sensor_names=list(reversed(hopper_data.sensor_names))))
  other = renamed.save(str(tmp_path / 'layout.npz'))
  with pytest.raises(ValueError, match='reads sensors'):
    data.load(other)
  not_ours = tmp_path / 'other.npz'
  np.savez(not_ours, x=np.zeros(3))
  with pytest.raises(ValueError, match='not a zsl_jax dataset'):
    data.load(str(not_ours))


def test_interrupted_save_leaves_no_file(hopper_data, tmp_path, monkeypatch):
  def boom(*args, **kwargs):
    raise KeyboardInterrupt

  monkeypatch.setattr(np, 'savez', boom)
  with pytest.raises(KeyboardInterrupt):
    hopper_data.save(str(tmp_path / 'x.npz'))
  assert os.listdir(tmp_path) == []


def test_non_positive_counts_are_refused():
  for kwargs in ({'num_steps': 0}, {'num_steps': 10, 'num_envs': -1}):
    with pytest.raises(ValueError, match='positive'):
      data.collect('hopper', **{'num_envs': 2, **kwargs})


def test_cli_collect(hopper_data, tmp_path, capsys):
  out = str(tmp_path / 'cli.npz')
  args = ['collect', '--robot', 'hopper', '--steps', '240', '--envs', '4',
          '--episode-length', str(EPISODE), '--seed', '3', '--out', out,
          '--no-progress']
  assert cli.main(args) == 0
  line = capsys.readouterr().out.strip()
  assert 'hopper: 240 transitions in 4 envs x 60 steps' in line and out in line
  np.testing.assert_array_equal(data.load(out).obs, hopper_data.obs)
  # An existing file is kept without --force.
  assert cli.main(args) == 2
  assert '--force' in capsys.readouterr().err
  assert cli.main(args + ['--force']) == 0


@pytest.mark.parametrize('argv, message', [
    (['--robot', 'dog'], 'valid robots: hopper, halfcheetah, walker2d, ant, '
     'humanoid'),
    (['--robot', 'ant', '--steps', '0'], 'must be positive'),
    (['--robot', 'ant', '--envs', '-3'], 'must be positive'),
    (['--robot', 'ant', '--action-correlation', '1'], 'must be in [0, 1)'),
    (['--robot', 'ant', '--action-correlation', '0,x'], "'x' is not a number"),
])
def test_cli_refuses_bad_arguments(argv, message, tmp_path, capsys):
  with pytest.raises(SystemExit) as e:
    cli.main(['collect', '--out', str(tmp_path / 'x.npz')] + argv)
  assert e.value.code == 2 and message in capsys.readouterr().err


def test_collect_in_the_heading_frame(tmp_path, capsys):
  # The same seed in both frames: the same motion, read in two frames.
  world = data.collect('ant', 40, num_envs=2, seed=1, episode_length=EPISODE)
  out = str(tmp_path / 'heading.npz')
  assert cli.main(['collect', '--robot', 'ant', '--steps', '40', '--envs',
                   '2', '--episode-length', str(EPISODE), '--seed', '1',
                   '--velocity-frame', 'heading', '--out', out,
                   '--no-progress']) == 0
  heading = data.load(out, robot='ant')
  assert heading.meta['velocity_frame'] == 'heading'
  assert world.meta['velocity_frame'] == 'world'
  # The property reads the frame from the names, as for files whose meta
  # predates the key.
  assert (heading.velocity_frame, world.velocity_frame) == ('heading', 'world')
  assert heading.sensor_names == envs.sensor_spec('ant', 'heading').names
  np.testing.assert_array_equal(heading.actions, world.actions)
  col = lambda ds, n: ds.next_obs[..., ds.sensor_names.index(n)]
  # A rotation about z: the horizontal speed is kept, the frames differ.
  np.testing.assert_allclose(
      np.hypot(col(heading, 'vel_fwd'), col(heading, 'vel_side')),
      np.hypot(col(world, 'vel_x'), col(world, 'vel_y')), rtol=1e-4,
      atol=1e-5)
  assert not np.allclose(col(heading, 'vel_fwd'), col(world, 'vel_x'))
  for n in ('vel_z', 'roll', 'pitch', 'z', 'qpos:hip_1', 'qvel:ankle_4'):
    np.testing.assert_allclose(col(heading, n), col(world, n), atol=1e-5)
  # Planar robots have one frame only: a clear error, exit code 2.
  assert cli.main(['collect', '--robot', 'hopper', '--steps', '40',
                   '--velocity-frame', 'heading', '--out',
                   str(tmp_path / 'h.npz'), '--no-progress']) == 2
  assert 'x-z plane' in capsys.readouterr().err
