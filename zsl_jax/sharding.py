"""Data parallelism over the devices of a host (and of several hosts).

Every stage that batches over envs or windows (collection, the self-model
fit, brax's PPO) can spread that batch over a one-axis mesh named ``'data'``:
each device holds a slice of the leading (batch) axis, parameters are
replicated, and XLA (GSPMD) inserts the collectives, e.g. the mean of the
gradients over the devices. The code is the same on one device, on the GPUs
of one host and on several hosts.

Several hosts: start one process per host and call
``jax.distributed.initialize()`` in each before anything else touches jax
(on a SLURM or Open MPI cluster it needs no arguments; elsewhere pass
``coordinator_address='host0:1234', num_processes=N, process_id=i``, or set
``JAX_COORDINATOR_ADDRESS``, ``JAX_NUM_PROCESSES`` and ``JAX_PROCESS_ID``).
jax's own multi-process runtime then connects the processes; there is no
cluster code here. Then run the same code in every process: the helpers
below work on this process's devices (``jax.local_devices()``); brax's PPO
splits ``num_envs`` over ``jax.process_count()`` processes and their local
devices by itself.

On a CPU, ``XLA_FLAGS=--xla_force_host_platform_device_count=4`` (set before
jax starts) fakes 4 devices, which is how the tests run this code.
"""

from __future__ import annotations

import warnings

from typing import Any, Sequence

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec as P

AXIS = 'data'


def data_mesh(devices: Sequence[jax.Device] | None = None) -> Mesh:
  """A one-axis mesh (``'data'``) over ``devices`` (default: the local ones).

  Args:
    devices: the devices to spread the batch over; default
      ``jax.local_devices()``, all the accelerators of this host (after
      ``jax.distributed.initialize()``, still this process's only).

  Returns:
    The mesh.
  """
  devices = list(jax.local_devices() if devices is None else devices)
  if not devices:
    raise ValueError('data_mesh needs at least one device')
  return Mesh(np.array(devices), (AXIS,))


def batch_sharding(mesh: Mesh) -> NamedSharding:
  """Leading axis split over ``'data'``, the rest whole."""
  return NamedSharding(mesh, P(AXIS))


def replicated(mesh: Mesh) -> NamedSharding:
  """A full copy on every device of the mesh."""
  return NamedSharding(mesh, P())


def check_divisible(size: int, mesh: Mesh, what: str = 'the leading axis'
                    ) -> None:
  """Raises a clear ValueError unless ``size`` splits evenly over the mesh."""
  count = mesh.devices.size
  if size % count:
    raise ValueError(
        f'{what} has size {size}, which does not divide by the {count} '
        f'devices of the data mesh; use a multiple of {count} (or fewer '
        'devices)')


def divides(size: int, mesh: Mesh) -> bool:
  return size % mesh.devices.size == 0


def shard_batch(tree: Any, mesh: Mesh) -> Any:
  """Puts every leaf with its leading axis split over ``'data'``.

  Raises:
    ValueError: a leaf is a scalar, or its leading size does not divide by
      the device count.
  """
  sharding = batch_sharding(mesh)

  def put(x):
    shape = np.shape(x)
    if not shape:
      raise ValueError('shard_batch needs arrays with a leading (batch) axis, '
                       'got a scalar')
    check_divisible(shape[0], mesh)
    return jax.device_put(x, sharding)

  return jax.tree_util.tree_map(put, tree)


def replicate(tree: Any, mesh: Mesh) -> Any:
  """Puts a full copy of every leaf on every device of the mesh."""
  return jax.device_put(tree, replicated(mesh))


def mesh_for(size: int, devices: Sequence[jax.Device] | None = None
             ) -> Mesh | None:
  """The data mesh if it is worth using for a batch of ``size``, else None.

  None where there is one device only, or ``size`` does not divide by the
  device count (the caller then runs on one device, as before).
  """
  devices = list(jax.local_devices() if devices is None else devices)
  if len(devices) < 2:
    return None
  if size % len(devices):
    # Not an error (the result is the same), but the other devices idle.
    warnings.warn(f'a batch of {size} does not divide by the '
                  f'{len(devices)} local devices, so it runs on one of them; '
                  f'use a multiple of {len(devices)} to use them all',
                  stacklevel=2)
    return None
  return data_mesh(devices)
