"""The five MJX robots: reset, step, sensor layout, tasks, falls."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mujoco import mjx

from zsl_jax import envs

ROBOTS = list(envs.ROBOTS)
EXPECTED_SIZE = {'hopper': 10, 'halfcheetah': 16, 'walker2d': 16, 'ant': 22,
                 'humanoid': 40}


@pytest.fixture(scope='module', params=ROBOTS)
def rollout(request):
  """Resets one robot and steps it 5 times at random, in one jitted call.

  One compile per robot serves every test below (MJX compiles slowly on the
  CPU): the call also returns MuJoCo's own root-body height of the last state
  and a batch of two resets.
  """
  env = envs.make(request.param)
  root = int(env.mj_model.jnt_bodyid[0])

  @jax.jit
  def run(rng):
    state = env.reset(rng)

    def body(s, key):
      a = jax.random.uniform(key, (env.action_size,), minval=-1, maxval=1)
      s = env.step(s, a)
      x = env.base_position(s.pipeline_state)[0]
      return s, (s.obs, s.reward, s.done, x)

    keys = jax.random.split(rng, 5)
    last, traj = jax.lax.scan(body, state, keys)
    root_z = mjx.forward(env.sys, last.pipeline_state).xpos[root, 2]
    batch = jax.vmap(env.reset)(jax.random.split(rng, 2)).obs
    # One more physics step: MuJoCo's Euler integrator moves the base by
    # exactly timestep * (new velocity), which pins the velocity columns.
    after = mjx.step(env.sys, last.pipeline_state)
    moved = (env.base_position(after) - env.base_position(last.pipeline_state))
    velocity = (moved / env.mj_model.opt.timestep, env.observe(after))
    return state, last, traj, root_z, batch, velocity

  return env, run(jax.random.PRNGKey(0))


def test_registry_lists_the_five_robots_and_two_tasks():
  assert set(envs.ROBOTS) == set(EXPECTED_SIZE)
  assert {'walk', 'jump'} <= set(envs.TASKS)


def test_reset_and_step_without_nan_and_match_spec(rollout):
  env, (state0, last, (obs, reward, done, _), _, _, _) = rollout
  spec = envs.sensor_spec(env.robot.name)
  assert spec.size == EXPECTED_SIZE[env.robot.name] == env.observation_size
  assert state0.obs.shape == (spec.size,) and obs.shape == (5, spec.size)
  assert state0.obs.dtype == jnp.float32 and obs.dtype == jnp.float32
  assert np.isfinite(np.asarray(obs)).all() and np.isfinite(reward).all()
  # The pytree of a reset state and a stepped one agree (no recompile).
  assert (jax.tree_util.tree_structure(state0)
          == jax.tree_util.tree_structure(last))
  for a, b in zip(jax.tree_util.tree_leaves(state0),
                  jax.tree_util.tree_leaves(last)):
    assert a.dtype == b.dtype and a.shape == b.shape


def test_sensor_layout_reads_the_right_quantities(rollout):
  env, (state0, last, _, root_z, _, _) = rollout
  spec, data = env.spec, last.pipeline_state
  obs = np.asarray(last.obs)
  # Height from qpos agrees with MuJoCo's own kinematics of the root body.
  np.testing.assert_allclose(obs[spec.index('z')], root_z, atol=1e-5)
  # Joint columns are the actuated hinges, by name.
  for i, name in enumerate(spec.joint_names):
    jid = env.mj_model.joint(name).id
    np.testing.assert_allclose(
        obs[spec.index(f'qpos:{name}')],
        data.qpos[env.mj_model.jnt_qposadr[jid]], atol=1e-6)
    np.testing.assert_allclose(
        obs[spec.index(f'qvel:{name}')],
        data.qvel[env.mj_model.jnt_dofadr[jid]], atol=1e-6)
  assert len(spec.joint_names) == env.action_size
  # Reset starts near the standing height.
  assert abs(float(state0.obs[spec.index('z')])
             - env.robot.standing_height) < 0.15
  if env.robot.planar:
    assert not spec.has('vel_y') and not spec.has('roll')
  else:
    assert spec.has('vel_y') and spec.has('roll')


def test_velocity_columns_are_the_base_velocity(rollout):
  env, (*_, (fd, obs)) = rollout
  fd, obs = np.asarray(fd), np.asarray(obs)
  axes = ('vel_x', 'vel_y', 'vel_z') if not env.robot.planar else (
      'vel_x', 'vel_z')
  for name in axes:
    axis = 'xyz'.index(name[-1])
    np.testing.assert_allclose(obs[env.spec.index(name)], fd[axis],
                               atol=2e-3 * max(1.0, abs(fd[axis])))


def _ctx(robot):
  return envs.TaskContext(robot=envs.get_robot(robot),
                          spec=envs.sensor_spec(robot))


def _state(robot, **values):
  spec = envs.sensor_spec(robot)
  s = np.zeros(spec.size, np.float32)
  s[spec.index('z')] = envs.get_robot(robot).standing_height
  for k, v in values.items():
    s[spec.index(k)] = v
  return jnp.asarray(s)


@pytest.mark.parametrize('robot', ['ant', 'hopper'])
def test_walk_reward_is_forward_velocity(robot):
  ctx, a = _ctx(robot), jnp.zeros(envs.make(robot).action_size)
  s, s2 = _state(robot), _state(robot, vel_x=1.7, vel_z=-0.4)
  reward, done = envs.reward_and_done(envs.get_task('walk'), ctx, s, a, s2)
  assert float(reward) == pytest.approx(1.7) and float(done) == 0.0


@pytest.mark.parametrize('robot', ['ant', 'walker2d'])
def test_jump_reward_and_height_termination(robot):
  ctx, a = _ctx(robot), jnp.zeros(3)
  cfg = envs.get_robot(robot)
  jump = envs.get_task('jump')
  s = _state(robot)
  low = _state(robot, vel_z=0.9, z=cfg.standing_height + 0.5 * cfg.jump_height)
  high = _state(robot, vel_z=0.9, z=cfg.standing_height + 1.01 * cfg.jump_height)
  r, d = envs.reward_and_done(jump, ctx, s, a, low)
  assert float(r) == pytest.approx(0.9) and float(d) == 0.0
  r, d = envs.reward_and_done(jump, ctx, s, a, high)
  assert float(r) == pytest.approx(0.9) and float(d) == 1.0


@pytest.mark.parametrize('robot', ['ant', 'hopper', 'humanoid'])
def test_falls_end_episodes_under_every_task(robot):
  ctx = _ctx(robot)
  cfg = envs.get_robot(robot)
  fallen = _state(robot, z=cfg.healthy_z[0] - 0.05)
  for task in ('walk', 'jump'):
    _, done = envs.reward_and_done(envs.get_task(task), ctx, fallen,
                                   jnp.zeros(3), fallen)
    assert float(done) == 1.0
  if np.isfinite(cfg.healthy_pitch[1]):
    tilted = _state(robot, pitch=cfg.healthy_pitch[1] + 0.1)
    assert bool(envs.fallen(ctx, tilted))
  assert not bool(envs.fallen(ctx, _state(robot)))


def test_register_a_task_needs_nothing_else():
  def backwards(ctx, s, a, s2):
    return -s2[ctx.spec.index('vel_x')], jnp.zeros((), bool)

  envs.register_task('test_backwards', backwards, overwrite=True)
  env = envs.make('ant', task='test_backwards')
  ctx = env.ctx
  r, _ = envs.reward_and_done(envs.get_task('test_backwards'), ctx,
                              _state('ant'), jnp.zeros(8),
                              _state('ant', vel_x=2.0))
  assert float(r) == -2.0 and env.task_name == 'test_backwards'
  with pytest.raises(ValueError, match='already registered'):
    envs.register_task('test_backwards', lambda *a: a)


def test_unknown_names_list_the_valid_ones():
  with pytest.raises(ValueError, match='valid robots: hopper, halfcheetah'):
    envs.make('dog')
  with pytest.raises(ValueError, match='valid tasks: .*walk.*jump'):
    envs.make('ant', task='fly')
  with pytest.raises(KeyError, match='no sensor'):
    envs.sensor_spec('hopper').index('roll')
  with pytest.raises(ValueError, match='positive'):
    envs.make('ant', episode_length=0)


def test_batched_through_vmap(rollout):
  env, (_, _, _, _, batch, _) = rollout
  assert batch.shape == (2, env.observation_size)
  # Different keys give different resets.
  assert not np.allclose(batch[0], batch[1])


def test_step_keeps_metric_keys_that_wrappers_add(rollout):
  env, (state0, *_) = rollout
  # brax's EvalWrapper adds metrics['reward'] and scans the inner step: the
  # key must survive a step (the scan carry keeps one structure).
  state = state0.replace(metrics=dict(state0.metrics, reward=state0.reward))
  out = jax.eval_shape(env.step, state, jnp.zeros(env.action_size))
  assert set(out.metrics) == set(state.metrics)


@pytest.mark.parametrize('robot', ROBOTS)
def test_every_robot_steps_with_the_fast_newton_settings(robot):
  from zsl_jax.envs import mjx_env, robots
  cfg = envs.get_robot(robot)
  assert cfg.mjx_options == robots.FAST_NEWTON
  mj_model, mjx_model, _ = mjx_env.load_model(cfg)
  for m in (mj_model, mjx_model):
    assert int(m.opt.solver) == 2 and int(m.opt.iterations) == 1
    assert int(m.opt.ls_iterations) == 4
  # The XML's own settings stay one replace away (brax's planar envs).
  xml_model, _, _ = mjx_env.load_model(cfg.replace(
      mjx_options=robots.XML_SOLVER))
  assert int(xml_model.opt.iterations) > 1


# -- the heading frame (free base: ant, humanoid) ----------------------------
def _yawed(env, heading, v_world):
  """qpos/qvel of ``env`` at its rest pose turned by ``heading`` about z,
  its base moving at world velocity ``v_world``."""
  qpos = np.array(env.mj_model.qpos0, np.float32)
  qpos[3:7] = [np.cos(heading / 2), 0.0, 0.0, np.sin(heading / 2)]
  qvel = np.zeros(env.mj_model.nv, np.float32)
  qvel[:3] = v_world
  qvel[6:] = 0.1 * np.arange(env.mj_model.nv - 6)  # joints move too
  return jnp.asarray(qpos), jnp.asarray(qvel)


@pytest.mark.parametrize('robot', ['ant', 'humanoid'])
def test_heading_frame_turns_the_base_velocity_with_the_yaw(robot):
  world, heading = envs.make(robot), envs.make(robot, velocity_frame='heading')
  assert heading.spec.velocity_frame == 'heading'
  assert heading.spec.forward == 'vel_fwd' and world.spec.forward == 'vel_x'
  assert (envs.forward_velocity(heading.spec.names),
          envs.forward_velocity(world.spec.names)) == ('vel_fwd', 'vel_x')
  assert heading.spec.lateral == 'vel_side' and world.spec.lateral == 'vel_y'
  # Only the two horizontal velocities are renamed, in place.
  swap = {'vel_x': 'vel_fwd', 'vel_y': 'vel_side'}
  assert heading.spec.names == tuple(swap.get(n, n) for n in world.spec.names)
  assert envs.velocity_frame(heading.spec.names) == 'heading'
  assert envs.velocity_frame(world.spec.names) == 'world'
  theta, speed = 0.7, 1.5
  along = speed * np.array([np.cos(theta), np.sin(theta), 0.3])
  across = speed * np.array([-np.sin(theta), np.cos(theta), 0.0])
  for v, fwd, side in ((along, speed, 0.0), (across, 0.0, speed)):
    qpos, qvel = _yawed(world, theta, v)
    w = np.asarray(envs.sensors.sensor_state(world.layout, qpos, qvel))
    h = np.asarray(envs.sensors.sensor_state(heading.layout, qpos, qvel))
    hs = heading.spec
    np.testing.assert_allclose(
        [h[hs.index('vel_fwd')], h[hs.index('vel_side')]], [fwd, side],
        atol=1e-5)
    np.testing.assert_allclose(w[world.spec.index('vel_x')], v[0], atol=1e-6)
    # Everything else reads the same in both frames (roll and pitch do not
    # depend on the yaw).
    keep = [i for i, n in enumerate(world.spec.names) if n not in swap]
    np.testing.assert_allclose(h[keep], w[keep], atol=1e-5)
  # Facing along world x the two frames agree.
  qpos, qvel = _yawed(world, 0.0, along)
  np.testing.assert_allclose(
      envs.sensors.sensor_state(heading.layout, qpos, qvel),
      envs.sensors.sensor_state(world.layout, qpos, qvel), atol=1e-6)


def test_walk_in_the_heading_frame_rewards_vel_fwd():
  env = envs.make('ant', velocity_frame='heading')
  s = np.zeros(env.spec.size, np.float32)
  s[env.spec.index('z')] = env.robot.standing_height
  s2 = s.copy()
  s2[env.spec.index('vel_fwd')], s2[env.spec.index('vel_side')] = 1.3, -2.0
  r, done = envs.reward_and_done(env._task, env.ctx, jnp.asarray(s),
                                 jnp.zeros(env.action_size), jnp.asarray(s2))
  assert float(r) == pytest.approx(1.3) and float(done) == 0.0
  with pytest.raises(KeyError, match='no sensor'):
    env.spec.index('vel_x')


def test_velocity_frame_is_checked():
  with pytest.raises(ValueError, match='x-z plane'):
    envs.make('hopper', velocity_frame='heading')
  with pytest.raises(ValueError, match='velocity_frame must be one of'):
    envs.make('ant', velocity_frame='body')
  with pytest.raises(ValueError, match='x-z plane'):
    envs.get_robot('walker2d').replace(velocity_frame='heading')
  assert envs.make('hopper', velocity_frame='world').spec == \
      envs.sensor_spec('hopper')
