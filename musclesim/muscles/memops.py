"""Block moves inside one array for the kernels: LLVM's ``memmove``/``memset`` instead of loops.

numba compiles an element loop ``n[i] = n[i - k]`` that shifts part of an array by ``k`` places to
one load and one store per element (measured: ~0.7 ns per element for the Huxley window's shift);
``memmove`` moves the same bytes with vector instructions. The result is the same array, bit for
bit (a move copies bytes; it does no arithmetic).
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["move", "zero"]


def _element(context, builder, aty, ary_val, index):
    ary = context.make_array(aty)(context, builder, ary_val)
    return cgutils.gep(builder, ary.data, index)


@intrinsic
def move(typingctx, arr, dst, src, count):
    """``arr[dst:dst + count] = arr[src:src + count]`` for a C-contiguous 1-d array, the ranges
    allowed to overlap (``count`` <= 0: nothing). No bounds check: the caller's indices must lie
    in the array."""
    if not (isinstance(arr, types.Array) and arr.ndim == 1 and arr.layout == "C"):
        return None
    sig = types.void(arr, types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        aty = signature.args[0]
        count = args[3]
        with builder.if_then(builder.icmp_signed(">", count, count.type(0))):
            d = _element(context, builder, aty, args[0], args[1])
            s = _element(context, builder, aty, args[0], args[2])
            cgutils.raw_memmove(builder, d, s, count, context.get_abi_sizeof(context.get_data_type(aty.dtype)))
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def zero(typingctx, arr, start, count):
    """``arr[start:start + count] = 0`` (all bytes zero: +0.0 for floats) for a C-contiguous 1-d
    array (``count`` <= 0: nothing). No bounds check."""
    if not (isinstance(arr, types.Array) and arr.ndim == 1 and arr.layout == "C"):
        return None
    sig = types.void(arr, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        aty = signature.args[0]
        count = args[2]
        with builder.if_then(builder.icmp_signed(">", count, count.type(0))):
            ptr = _element(context, builder, aty, args[0], args[1])
            size = builder.mul(count, count.type(context.get_abi_sizeof(context.get_data_type(aty.dtype))))
            cgutils.memset(builder, ptr, size, 0)
        return context.get_dummy_value()
    return sig, codegen
