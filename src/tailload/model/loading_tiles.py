"""Two steps of the internal loads, as vector instructions written out.

:func:`tailload.model.loading_kernel._partial_block` multiplies, at every time sample, the
node values of one 16-node piece (8 integrands x 16 nodes) by the partial weights of the
sections of a run inside it (16 nodes x the run's sections): 128 multiply-adds per
section, the largest part of the internal loads' work at 100 sections and more. Written
in Python, the compiler takes it as eight loops of one long chain each and reaches about
half of what this machine's vector units can do. :func:`partial_block` hands the compiler
the tile instead: for 16 sections at a time (two vectors of eight doubles), the 16 weight
rows are loaded once and every node value is broadcast into eight running sums per
integrand, 16 sums held in vector registers, then stored. Each sum is still the section's
own, node by node from the first.

:func:`output_tiles` writes the loads of a run of sections that share their first piece
and first body beyond: the operations of
:func:`tailload.model.loading_kernel._store_loads` on vectors of eight sections, their x,
y and z components interleaved by shuffles into whole-vector stores (the one-by-one loop
stores 18 numbers per section, one at a time).

The multiply-adds are LLVM's ``fmuladd``: fused where the machine has the instruction, as
the kernels' contractions are, else a multiply and an add, so the numbers are bit for bit
those of the Python loops compiled with contractions. Imported only when the kernels are
compiled (it needs numba and llvmlite, numba's code generator); without numba the Python
loops run. The intrinsics accept C-contiguous float64 arrays only.
"""

from __future__ import annotations

from typing import Any

import numba
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["OUTPUT_TILE", "TILE", "output_tiles", "partial_block"]

#: Sections per tile: two vectors of eight doubles (AVX-512 registers; on narrower
#: machines the compiler splits each vector in two or four).
TILE = 16

#: Sections per tile of :func:`output_tiles` (one vector of eight doubles per quantity).
OUTPUT_TILE = 8

#: Nodes of a piece holding a run of sections, and integrands per node.
_NODES = 16
_ROWS = 8
_WIDTH = 8  # doubles per vector in the generated code


def _tile_code(context: Any, builder: Any, sig: Any, args: Any) -> Any:
    """LLVM code of :func:`_tile`: ``part[c, j:j + TILE] = sum_q wt[q, j:j + TILE] *
    vals[c, n0 + q]`` for ``c < 8``, ``q < 16`` in that order, one multiply-add
    (``fmuladd``) per term from a zero start (as ``d = 0.0; d += w * v`` compiled with
    contractions)."""
    wt_t, vals_t, _, _, part_t = sig.args
    wt = context.make_array(wt_t)(context, builder, args[0])
    vals = context.make_array(vals_t)(context, builder, args[1])
    part = context.make_array(part_t)(context, builder, args[4])
    n0, j = args[2], args[3]
    i64 = ir.IntType(64)
    f64 = ir.DoubleType()
    vec = ir.VectorType(f64, _WIDTH)
    fma = cgutils.get_or_insert_function(
        builder.module, ir.FunctionType(vec, [vec, vec, vec]), "llvm.fmuladd.v8f64"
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


def _contiguous(*arrays: Any) -> bool:
    """Whether every argument type is a C-contiguous float64 array (what the generated
    code's whole-vector loads and stores assume)."""
    return all(
        isinstance(a, types.Array) and a.dtype == types.float64 and a.layout == "C" for a in arrays
    )


@intrinsic
def _tile(typingctx: Any, wt: Any, vals: Any, n0: Any, j: Any, part: Any) -> Any:
    """One tile of :func:`partial_block`: sections ``j .. j + TILE - 1``, piece nodes
    ``n0 .. n0 + 15`` (``wt (16, m)``, ``vals (8, n_nodes)``, ``part (8, m)``, ``j + TILE
    <= m``; only the array types are checked)."""
    if not _contiguous(wt, vals, part):
        return None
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


def _output_tile_code(context: Any, builder: Any, sig: Any, args: Any) -> Any:
    """LLVM code of :func:`_output_tile`: the loads of sections ``j .. j + 7`` into
    ``out[t, :, j:j + 8, :]``, the operations of
    :func:`tailload.model.loading_kernel._section_outputs` on vectors of eight sections
    (its multiply-adds ``fmuladd``, as the compiled loop's contractions), each vector of
    x, y and z components interleaved into three contiguous vectors of ``out``."""
    out_t, _, _, part_t, pos_t, mb_t, pieces_t, _, bodies_t, _, _ = sig.args
    out = context.make_array(out_t)(context, builder, args[0])
    part = context.make_array(part_t)(context, builder, args[3])
    pos = context.make_array(pos_t)(context, builder, args[4])
    mb = context.make_array(mb_t)(context, builder, args[5])
    pieces = context.make_array(pieces_t)(context, builder, args[6])
    bodies = context.make_array(bodies_t)(context, builder, args[8])
    t, j, pf, fb, gravity = args[1], args[2], args[7], args[9], args[10]
    i32, i64, f64 = ir.IntType(32), ir.IntType(64), ir.DoubleType()
    vec = ir.VectorType(f64, _WIDTH)
    fma = cgutils.get_or_insert_function(
        builder.module, ir.FunctionType(vec, [vec, vec, vec]), "llvm.fmuladd.v8f64"
    )

    def at(aryty: Any, ary: Any, *inds: Any) -> Any:
        idx = [i if isinstance(i, ir.Value) else ir.Constant(i64, i) for i in inds]
        return cgutils.get_item_pointer(context, builder, aryty, ary, idx)

    def load_vector(aryty: Any, ary: Any, *inds: Any) -> Any:
        return builder.load(builder.bitcast(at(aryty, ary, *inds), vec.as_pointer()), align=8)

    undef = ir.Constant(vec, ir.Undefined)

    def splat(x: Any) -> Any:
        first = builder.insert_element(undef, x, ir.Constant(i32, 0))
        return builder.shuffle_vector(
            first, undef, ir.Constant(ir.VectorType(i32, _WIDTH), [0] * _WIDTH)
        )

    def shuffle(a: Any, b: Any, mask: list[int]) -> Any:
        return builder.shuffle_vector(a, b, ir.Constant(ir.VectorType(i32, len(mask)), mask))

    zero = ir.Constant(vec, [ir.Constant(f64, 0.0)] * _WIDTH)
    g = splat(gravity)
    minus_g = builder.fsub(zero, g)  # -gravity (exact)

    def neg(x: Any) -> Any:  # -x, exact (fneg)
        return builder.fmul(x, ir.Constant(vec, [ir.Constant(f64, -1.0)] * _WIDTH))

    pc = [splat(builder.load(at(pieces_t, pieces, pf, c))) for c in range(_ROWS)]
    bc = [splat(builder.load(at(bodies_t, bodies, fb, c))) for c in range(9)]
    s = [builder.fadd(pc[c], load_vector(part_t, part, c, j)) for c in range(_ROWS)]
    x = [load_vector(pos_t, pos, c, j) for c in range(3)]
    ng0 = builder.call(fma, [minus_g, load_vector(mb_t, mb, j), neg(bc[0])])
    ni = [builder.fsub(neg(s[c]), bc[1 + c]) for c in range(3)]
    bi = [builder.fadd(s[3 + c], bc[6 + c]) for c in range(3)]
    bg1 = builder.call(fma, [g, s[7], bc[4]])
    bg2 = builder.call(fma, [minus_g, s[6], bc[5]])

    def plus_zero(v: Any) -> Any:  # + 0.0: negative zeros become zeros
        return builder.fadd(v, zero)

    def cross_minus(bv: Any, a1: Any, b1: Any, a2: Any, b2: Any) -> Any:  # -bv - (a1 b1 - a2 b2)
        inner = builder.call(fma, [a1, b1, neg(builder.fmul(a2, b2))])
        return plus_zero(builder.fsub(neg(bv), inner))

    parts = [
        (plus_zero(ng0), zero, zero),
        tuple(plus_zero(v) for v in ni),
        (
            zero,
            plus_zero(builder.call(fma, [neg(x[2]), ng0, neg(bg1)])),
            plus_zero(builder.call(fma, [x[1], ng0, neg(bg2)])),
        ),
        (
            cross_minus(bi[0], x[1], ni[2], x[2], ni[1]),
            cross_minus(bi[1], x[2], ni[0], x[0], ni[2]),
            cross_minus(bi[2], x[0], ni[1], x[1], ni[0]),
        ),
    ]
    parts.append(tuple(builder.fadd(parts[0][c], parts[1][c]) for c in range(3)))
    parts.append(tuple(builder.fadd(parts[2][c], parts[3][c]) for c in range(3)))
    # (x0..x7), (y0..y7), (z0..z7) -> x0 y0 z0 x1 y1 z1 ... as three vectors
    source = [(k % 3) * _WIDTH + k // 3 for k in range(3 * _WIDTH)]
    for p, (vx, vy, vz) in enumerate(parts):
        xyz = shuffle(
            shuffle(vx, vy, list(range(16))), shuffle(vz, vz, list(range(16))), list(range(32))
        )
        target = builder.bitcast(at(out_t, out, t, p, j, 0), vec.as_pointer())
        for m in range(3):
            piece = shuffle(xyz, xyz, source[_WIDTH * m : _WIDTH * (m + 1)])
            builder.store(piece, builder.gep(target, [ir.Constant(i64, m)]), align=8)
    return context.get_dummy_value()


@intrinsic
def _output_tile(
    typingctx: Any,
    out: Any,
    t: Any,
    j: Any,
    part: Any,
    pos: Any,
    mass_beyond: Any,
    pieces: Any,
    pf: Any,
    bodies: Any,
    fb: Any,
    gravity: Any,
) -> Any:
    """One tile of :func:`output_tiles`: sections ``j .. j + 7`` (only the array types
    are checked)."""
    if not _contiguous(out, part, pos, mass_beyond, pieces, bodies):
        return None
    sig = types.void(
        out, types.intp, types.intp, part, pos, mass_beyond, pieces, types.intp, bodies,
        types.intp, types.float64,
    )  # fmt: skip
    return sig, _output_tile_code


def _output_tiles(out, t, a, b, part, pos, mass_beyond, pieces, pf, bodies, fb, gravity):
    """:func:`tailload.model.loading_kernel._section_outputs` of sections ``a .. b - 1``
    (at least :data:`OUTPUT_TILE`), eight at a time: whole tiles from ``a``, the last one
    ending at ``b`` (overlapping the one before it: its sections are written twice, with
    the same numbers)."""
    if b - a < OUTPUT_TILE:
        raise ValueError("output_tiles: a run of fewer sections than a tile")
    j = a
    while j + OUTPUT_TILE < b:
        _output_tile(out, t, j, part, pos, mass_beyond, pieces, pf, bodies, fb, gravity)
        j += OUTPUT_TILE
    _output_tile(out, t, b - OUTPUT_TILE, part, pos, mass_beyond, pieces, pf, bodies, fb, gravity)


output_tiles = numba.njit(**_OPTIONS)(_output_tiles)
