"""One GRU step: its equations in XLA ops, and the same as one Pallas kernel.

:func:`gru_equations` is :class:`~zsl_jax.selfmodel.networks.GRUCell`'s
step (``nn.GRUCell``'s equations, its six products done as two), and what
every default cell computes. :func:`gru_kernel` computes the same step as
a single Pallas (Triton) kernel, ``GRU_CELLS['pallas']``: an experiment,
**slower than XLA on the one card measured, so no default uses it.**

Why it was tried: XLA computes the step as a cuBLAS GEMM ``h @ W_h`` whose
[B, 3H] result goes to memory, then a fusion that reads it back with ``h``
and the action and writes the new ``h``; at 16,384 envs and H = 256 that is
48 MB written and read every step of a model env. The kernel computes the
three gates' products in tiles and applies the gates to each tile in
registers, so only ``h`` and the new ``h`` touch memory. What it measured
(``benchmarks/gru_step.py``, one H100, jax 0.11.2, session 53): the cell
alone at the best of ten tilings (128x64x32, 8 warps), hopper's 3 inputs,
29.5 against XLA's 23.0 us a step at 4,096 rows and 109.2 against 78.2 at
16,384 (humanoid's 17 GEMM-projected inputs at 4,096 rows: 29.5 against
34.4, the one case it won); hopper's model env step 184.0 against 127.1 us
(16,384 envs, tiling 64x64x32, 4 warps); PPO in it 0.899 of the ceiling
against 0.926. The
memory the kernel saves costs less than what Triton's TF32 products and
the weights reloaded per row block cost it. Kept, tested, so that its
tiling can be tuned on other cards; :class:`KernelConfig`.

The same function as the cell, to float rounding: the recurrent products at
TensorFloat-32 like XLA's default for float32 on these GPUs (float32 where
``jax_default_matmul_precision`` asks for it), an action of at most
``elementwise_inputs`` features projected by float32 multiply-adds as the
cell does, a larger input by a product. Its derivative is the XLA cell's
(a custom JVP through :func:`gru_equations`), so a model env stepped with it
can still be differentiated, in forward and reverse mode.

Batching: the kernel wants the whole batch in one launch, so ``vmap`` does
not add a grid axis per env (as ``pallas_call``'s own rule would: one
program per row), but folds the vmapped axis into the rows, or, where the
weights are vmapped too (an ensemble's members), into a members axis of the
grid. Off a GPU it runs in Pallas' interpreter (slow; for tests).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp

# Weights of one cell, in this order: w_ir, w_iz, w_in [I, H]; b_ir, b_iz,
# b_in [H]; w_hr, w_hz, w_hn [H, H]; b_hn [H] (GRUCell's / nn.GRUCell's
# parameters: the recurrent r and z products have no bias).
N_WEIGHTS = 10


@dataclasses.dataclass(frozen=True)
class KernelConfig:
  """Tiling of the kernel (Triton block sizes, all powers of 2).

  Attributes:
    block_rows: rows of the batch per program.
    block_cols: columns of H per program (each gate's).
    block_k: the recurrent product's reduction step.
    num_warps: Triton warps per program.
    num_stages: Triton's software-pipelining stages.
  """

  # The best of ten tilings for a GRU-256 at 4,096 and 16,384 rows on one
  # H100 (benchmarks/gru_step.py, session 53).
  block_rows: int = 128
  block_cols: int = 64
  block_k: int = 32
  num_warps: int = 8
  num_stages: int = 2

  def __post_init__(self):
    for f in ('block_rows', 'block_cols', 'block_k'):
      v = getattr(self, f)
      if v < 16 or v & (v - 1):
        raise ValueError(f'{f} must be a power of 2 of at least 16, got {v}')


def kernel_tiles(hidden: int, config: KernelConfig = KernelConfig()) -> bool:
  """Whether the kernel tiles a width-``hidden`` cell (else: the XLA step)."""
  return (hidden % config.block_cols == 0 and hidden % config.block_k == 0)


@jax.custom_jvp
def small_input_projection(x: jax.Array, w: jax.Array) -> jax.Array:
  """``x @ w`` as I multiply-adds of broadcasts (x: [..., I], w: [I, F]).

  Elementwise work, which XLA fuses into the consumer's kernel: no GEMM and
  no [..., F] result written to memory and read back. Its derivative is the
  product's own, ``dx @ w + x @ dw`` (a custom JVP, so forward mode works
  too), whose transpose makes a gradient of two GEMMs: differentiated as
  written, its I reductions over the batch made a fit's step on a GPU 15 %
  slower for ant's 8 actions (session 52).
  """
  out = x[..., 0:1] * w[0]
  for k in range(1, x.shape[-1]):
    out = out + x[..., k:k + 1] * w[k]
  return out


@small_input_projection.defjvp
def _projection_jvp(primals, tangents):
  x, w = primals
  dx, dw = tangents
  return small_input_projection(x, w), dx @ w + x @ dw


def gru_equations(h, x, weights, *, elementwise_inputs: int = 0):
  """The GRU step in XLA ops (``nn.GRUCell``'s equations, order of additions).

  Args:
    h: [..., H]; x: [..., I]; weights: the N_WEIGHTS arrays, in the order
      of :func:`gru_kernel`'s.
    elementwise_inputs: inputs of at most this many features are projected
      by :func:`small_input_projection`, larger ones by a GEMM.

  Returns:
    The new hidden state, [..., H].
  """
  w_i, b_i, w_h, b_hn = weights[0:3], weights[3:6], weights[6:9], weights[9]
  w_in = jnp.concatenate(w_i, axis=1)  # [I, 3H]
  gi = (small_input_projection(x, w_in) if x.shape[-1] <= elementwise_inputs
        else x @ w_in)
  gi = jnp.split(gi, 3, axis=-1)
  gh = jnp.split(h @ jnp.concatenate(w_h, axis=1), 3, axis=-1)
  # Biases per gate, in flax's order of additions, not concatenated: a
  # concatenation with the absent hr / hz biases is a pad that XLA does
  # not constant-fold, one more launch a step.
  r = jax.nn.sigmoid((gi[0] + b_i[0]) + gh[0])
  z = jax.nn.sigmoid((gi[1] + b_i[1]) + gh[1])
  n = jnp.tanh((gi[2] + b_i[2]) + r * (gh[2] + b_hn))
  return (1.0 - z) * n + z * h


def _next_pow2(n: int) -> int:
  return 1 << max(0, (n - 1).bit_length())


def _precision():
  # XLA's default float32 product on an H100/H200 is TF32 (session 52); so is
  # Triton's. Honour a user's request for full float32.
  p = str(jax.config.jax_default_matmul_precision or '').lower()
  full = p in ('highest', 'float32', 'precision.highest', 'f32')
  return jax.lax.Precision.HIGHEST if full else jax.lax.Precision.DEFAULT


def _kernel(h_ref, hj_ref, x_ref, wir, wiz, win, bir, biz, bin_, whr, whz,
            whn, bhn, o_ref, *, hidden, n_in, elementwise, block_k,
            precision):
  """One [block_rows, block_cols] tile of the new h, for one member."""
  from jax.experimental import pallas as pl
  if elementwise:
    # The action's projection as float32 multiply-adds, like the XLA cell.
    def proj(w):
      acc = x_ref[:, 0][:, None] * w[0, :][None, :]
      for k in range(1, n_in):
        acc = acc + x_ref[:, k][:, None] * w[k, :][None, :]
      return acc
  else:
    x = x_ref[...]
    def proj(w):
      return jnp.dot(x, w[...], precision=precision)
  gi_r, gi_z, gi_n = proj(wir), proj(wiz), proj(win)
  acc_r = acc_z = acc_n = None
  for k in range(0, hidden, block_k):  # H / block_k static steps
    hk = h_ref[:, pl.ds(k, block_k)]
    dr = jnp.dot(hk, whr[pl.ds(k, block_k), :], precision=precision)
    dz = jnp.dot(hk, whz[pl.ds(k, block_k), :], precision=precision)
    dn = jnp.dot(hk, whn[pl.ds(k, block_k), :], precision=precision)
    acc_r = dr if acc_r is None else acc_r + dr
    acc_z = dz if acc_z is None else acc_z + dz
    acc_n = dn if acc_n is None else acc_n + dn
  r = jax.nn.sigmoid((gi_r + bir[...]) + acc_r)
  z = jax.nn.sigmoid((gi_z + biz[...]) + acc_z)
  n = jnp.tanh((gi_n + bin_[...]) + r * (acc_n + bhn[...]))
  o_ref[...] = ((1.0 - z) * n + z * hj_ref[...]).astype(o_ref.dtype)


def _launch(h, x, weights, *, elementwise_inputs, config, interpret):
  """h: [M, R, H], x: [M, R, I], weights with a leading [M] -> [M, R, H]."""
  # Imported here: Pallas is experimental, and its API moves between jax
  # versions (pl.dot went in 0.11); the rest of the package must not care.
  from jax.experimental import pallas as pl
  from jax.experimental.pallas import triton as plgpu
  m, rows, hidden = h.shape
  n_in = x.shape[-1]
  elementwise = n_in <= elementwise_inputs
  bm, bn = config.block_rows, config.block_cols
  # Block shapes must be powers of 2: pad the input (a product's K to 16).
  n_pad = _next_pow2(n_in) if elementwise else max(16, _next_pow2(n_in))
  rows_pad = -(-rows // bm) * bm
  x = jnp.pad(x, ((0, 0), (0, rows_pad - rows), (0, n_pad - n_in)))
  if rows_pad != rows:
    h = jnp.pad(h, ((0, 0), (0, rows_pad - rows), (0, 0)))
  w_i = [jnp.pad(w, ((0, 0), (0, n_pad - n_in), (0, 0))) for w in weights[0:3]]
  b = [w[:, None, :] for w in (*weights[3:6], weights[9])]  # [M, 1, H]
  w_h = list(weights[6:9])
  row = lambda mi, i, j: (mi, i, 0)  # a row block, all its columns
  col = lambda mi, i, j: (mi, 0, j)  # all rows of a column block
  tile = lambda mi, i, j: (mi, i, j)
  spec = lambda shape, index: pl.BlockSpec((None, *shape), index)
  in_specs = ([spec((bm, hidden), row), spec((bm, bn), tile),
               spec((bm, n_pad), row)]
              + [spec((n_pad, bn), col)] * 3 + [spec((1, bn), col)] * 3
              + [spec((hidden, bn), col)] * 3 + [spec((1, bn), col)])
  kernel = functools.partial(
      _kernel, hidden=hidden, n_in=n_in, elementwise=elementwise,
      block_k=config.block_k, precision=_precision())
  out = pl.pallas_call(
      kernel,
      out_shape=jax.ShapeDtypeStruct((m, rows_pad, hidden), h.dtype),
      grid=(m, rows_pad // bm, hidden // bn),
      in_specs=in_specs,
      out_specs=spec((bm, bn), tile),
      compiler_params=plgpu.CompilerParams(num_warps=config.num_warps,
                                           num_stages=config.num_stages),
      interpret=interpret,
  )(h, h, x, *w_i, *b[:3], *w_h, b[3])
  return out[:, :rows]


@functools.lru_cache(maxsize=None)
def _core(elementwise_inputs: int, config: KernelConfig, interpret: bool):
  """h [M, R, H], x [M, R, I], weights [M, ...] -> [M, R, H], custom-vmapped:
  a vmapped axis joins the rows (where the weights are shared) or the
  members (where they are not), so one launch serves the whole batch."""

  @jax.custom_batching.custom_vmap
  def core(h, x, *weights):
    return _launch(h, x, weights, elementwise_inputs=elementwise_inputs,
                   config=config, interpret=interpret)

  @core.def_vmap
  def _rule(axis_size, in_batched, h, x, *weights):
    h_b, x_b, *w_b = in_batched
    n = axis_size
    if not h_b:
      h = jnp.broadcast_to(h, (n, *h.shape))
    if not x_b:
      x = jnp.broadcast_to(x, (n, *x.shape))
    m, rows = h.shape[1], h.shape[2]
    if any(w_b):
      # [N, M, ...] -> [N * M, ...]: the vmapped axis becomes members.
      ws = [(w if b else jnp.broadcast_to(w, (n, *w.shape))) for w, b in
            zip(weights, w_b)]
      ws = [w.reshape(n * m, *w.shape[2:]) for w in ws]
      out = core(h.reshape(n * m, rows, -1), x.reshape(n * m, rows, -1), *ws)
      return out.reshape(n, m, rows, -1), True
    # [N, M, R, .] -> [M, N * R, .]: the vmapped axis becomes rows.
    fold = lambda a: jnp.moveaxis(a, 0, 1).reshape(m, n * rows, a.shape[-1])
    out = core(fold(h), fold(x), *weights)
    return jnp.moveaxis(out.reshape(m, n, rows, -1), 1, 0), True

  return core


@functools.lru_cache(maxsize=None)
def _step(elementwise_inputs: int, config: KernelConfig, interpret: bool):
  core = _core(elementwise_inputs, config, interpret)

  @jax.custom_jvp
  def step(h, x, *weights):
    lead = jnp.broadcast_shapes(h.shape[:-1], x.shape[:-1])
    h = jnp.broadcast_to(h, (*lead, h.shape[-1]))
    x = jnp.broadcast_to(x, (*lead, x.shape[-1]))
    rows = math.prod(lead)
    out = core(h.reshape(1, rows, h.shape[-1]), x.reshape(1, rows, -1),
               *(w[None] for w in weights))
    return out.reshape(h.shape)

  @step.defjvp
  def _jvp(primals, tangents):
    ref = lambda h, x, *w: gru_equations(
        h, x, w, elementwise_inputs=elementwise_inputs)
    _, dout = jax.jvp(ref, primals, tangents)
    return step(*primals), dout

  return step


def gru_kernel(h: jax.Array, x: jax.Array, weights, *,
               elementwise_inputs: int = 0,
               config: KernelConfig = KernelConfig(),
               interpret: bool | None = None) -> jax.Array:
  """The new hidden state of a GRU cell, by the Pallas kernel.

  Args:
    h: [..., H] hidden state (H a multiple of ``config.block_cols`` and
      ``config.block_k``; see :func:`kernel_tiles`).
    x: [..., I] input (leading dims broadcast against h's, as in the
      equations).
    weights: the N_WEIGHTS arrays, in order w_ir, w_iz, w_in ([I, H]),
      b_ir, b_iz, b_in ([H]), w_hr, w_hz, w_hn ([H, H]), b_hn ([H]).
    elementwise_inputs: as the cell's.
    config: the kernel's tiling.
    interpret: run in Pallas' interpreter; default: whenever the default
      backend is not a GPU.

  Returns:
    [..., H].
  """
  if len(weights) != N_WEIGHTS:
    raise ValueError(f'expected {N_WEIGHTS} weight arrays, got {len(weights)}')
  hidden, n_in = h.shape[-1], x.shape[-1]
  want = [(n_in, hidden)] * 3 + [(hidden,)] * 4 + [(hidden, hidden)] * 3
  want = want[:6] + want[7:] + want[6:7]  # the order of the arguments
  got = [tuple(w.shape) for w in weights]
  if got != want:
    raise ValueError(f'weight shapes {got} do not fit h [..., {hidden}] and '
                     f'x [..., {n_in}]: want {want}')
  if not kernel_tiles(hidden, config):
    raise ValueError(f'hidden size {hidden} does not tile by {config}')
  if interpret is None:
    interpret = jax.default_backend() != 'gpu'
  return _step(int(elementwise_inputs), config, bool(interpret))(
      h, x, *weights)
