"""The partial-piece sums of a run of sections, as vector instructions written out.

:func:`tailload.model.loading_kernel._partial_block` multiplies, at every time sample, the
node values of one 16-node piece (8 integrands x 16 nodes) by the partial weights of the
sections of a run inside it (16 nodes x the run's sections): 128 multiply-adds per
section, the largest part of the internal loads' work at 100 sections and more. Written
in Python, the compiler takes it as eight loops of one long chain each and reaches about
half of what this machine's vector units can do. :func:`partial_block` hands the compiler
the tile instead: for 16 sections at a time (two vectors of eight doubles), the 16 weight
rows are loaded once and every node value is broadcast into eight running sums per
integrand, 16 sums held in vector registers, then stored. Each sum is still the section's
own, node by node from the first, as fused multiply-adds: the numbers are bit for bit
those of the Python loop compiled with contractions.

Imported only when the kernels are compiled (it needs numba and llvmlite, numba's code
generator); without numba the Python loop runs.
"""

from __future__ import annotations

from typing import Any

import numba
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["TILE", "partial_block"]

#: Sections per tile: two vectors of eight doubles (AVX-512 registers; on narrower
#: machines the compiler splits each vector in two or four).
TILE = 16

#: Nodes of a piece holding a run of sections, and integrands per node.
_NODES = 16
_ROWS = 8
_WIDTH = 8  # doubles per vector in the generated code


def _tile_code(context: Any, builder: Any, sig: Any, args: Any) -> Any:
    """LLVM code of :func:`_tile`: ``part[c, j:j + TILE] = sum_q wt[q, j:j + TILE] *
    vals[c, n0 + q]`` for ``c < 8``, ``q < 16`` in that order, one fused multiply-add per
    term from a zero start (as ``d = 0.0; d += w * v`` compiled with contractions)."""
    wt_t, vals_t, _, _, part_t = sig.args
    wt = context.make_array(wt_t)(context, builder, args[0])
    vals = context.make_array(vals_t)(context, builder, args[1])
    part = context.make_array(part_t)(context, builder, args[4])
    n0, j = args[2], args[3]
    i64 = ir.IntType(64)
    f64 = ir.DoubleType()
    vec = ir.VectorType(f64, _WIDTH)
    fma = cgutils.get_or_insert_function(
        builder.module, ir.FunctionType(vec, [vec, vec, vec]), "llvm.fma.v8f64"
    )

    def row_stride(arr: Any) -> Any:  # elements between rows of a C-contiguous 2-D array
        return builder.sdiv(builder.extract_value(arr.strides, 0), ir.Constant(i64, 8))

    def vector_at(data: Any, index: Any) -> Any:
        return builder.bitcast(builder.gep(data, [index]), vec.as_pointer())

    ld_w, ld_v, ld_p = row_stride(wt), row_stride(vals), row_stride(part)
    halves = TILE // _WIDTH
    zero = ir.Constant(vec, [ir.Constant(f64, 0.0)] * _WIDTH)
    undef = ir.Constant(vec, ir.Undefined)
    splat = ir.Constant(ir.VectorType(ir.IntType(32), _WIDTH), [0] * _WIDTH)
    sums = [[zero] * halves for _ in range(_ROWS)]
    for q in range(_NODES):
        row = builder.add(builder.mul(ir.Constant(i64, q), ld_w), j)
        w = [
            builder.load(
                vector_at(wt.data, builder.add(row, ir.Constant(i64, _WIDTH * h))), align=8
            )
            for h in range(halves)
        ]
        for c in range(_ROWS):
            at = builder.add(
                builder.mul(ir.Constant(i64, c), ld_v), builder.add(n0, ir.Constant(i64, q))
            )
            x = builder.load(builder.gep(vals.data, [at]), align=8)
            x = builder.shuffle_vector(
                builder.insert_element(undef, x, ir.Constant(ir.IntType(32), 0)), undef, splat
            )
            for h in range(halves):
                sums[c][h] = builder.call(fma, [w[h], x, sums[c][h]])
    for c in range(_ROWS):
        start = builder.add(builder.mul(ir.Constant(i64, c), ld_p), j)
        for h in range(halves):
            target = vector_at(part.data, builder.add(start, ir.Constant(i64, _WIDTH * h)))
            builder.store(sums[c][h], target, align=8)
    return context.get_dummy_value()


@intrinsic
def _tile(typingctx: Any, wt: Any, vals: Any, n0: Any, j: Any, part: Any) -> Any:
    """One tile of :func:`partial_block`: sections ``j .. j + TILE - 1``, piece nodes
    ``n0 .. n0 + 15`` (arrays C-contiguous float64, ``wt (16, m)``, ``vals (8, n_nodes)``,
    ``part (8, m)``, ``j + TILE <= m``; nothing is checked)."""
    return types.void(wt, vals, types.intp, types.intp, part), _tile_code


def _partial_block(wt, vals, n0, a, b, part):
    """:func:`tailload.model.loading_kernel._partial_block` (same arguments and results,
    bit for bit): sections ``a .. b - 1`` in tiles of :data:`TILE`, into ``part[:, a:]``
    up to the next multiple of :data:`TILE` (the padding after ``b`` holds sums the caller
    ignores or a later run overwrites; ``wt`` and ``part`` must have that many columns)."""
    for j in range(a, b, TILE):
        _tile(wt, vals, n0, j, part)


#: Compiled once per installation (numba's cache), without reference counting (it
#: allocates nothing, as the sample loops that call it).
_OPTIONS: dict[str, Any] = {"cache": True, "error_model": "numpy", "_nrt": False}
partial_block = numba.njit(**_OPTIONS)(_partial_block)
