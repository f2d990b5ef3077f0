"""Raw memory for compiled MuJoCo callbacks: typed pointers from addresses, calls through function
addresses, the C allocator, and per-process constants reached through an external symbol.

MuJoCo hands its callbacks ``mjModel*`` / ``mjData*`` pointers; numba code reaches the fields at
byte offsets (:mod:`.plugin_abi` finds and checks them). Everything here is an ``@intrinsic``: it
compiles to a single LLVM instruction or call and keeps the code cacheable (no address of this
process is baked into the machine code: external symbols are resolved when the code is loaded).
"""

from __future__ import annotations

import numpy as np
from llvmlite import binding as llvm_binding
from llvmlite import ir as llvm_ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["f64p", "i64p", "i32p", "addr", "c_malloc", "c_free", "c_memcpy", "call_i32_pi", "call_i32_pii", "call_i32_ppi",
           "call_v_p", "call_v_ppii", "call_v_ppi", "external_consts"]


def _ptr_intrinsic(nbtype):
    @intrinsic
    def _ptr(typingctx, address):
        sig = types.CPointer(nbtype)(types.int64)

        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(types.CPointer(nbtype)))
        return sig, codegen
    return _ptr


#: ``float64*`` / ``int64*`` / ``int32*`` from an int64 address (for :func:`numba.carray`)
f64p = _ptr_intrinsic(types.float64)
i64p = _ptr_intrinsic(types.int64)
i32p = _ptr_intrinsic(types.int32)


@intrinsic
def addr(typingctx, ptr):
    """The int64 address of a ``voidptr`` argument."""
    sig = types.int64(types.voidptr)

    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], context.get_value_type(types.int64))
    return sig, codegen


_I64 = llvm_ir.IntType(64)
_I32 = llvm_ir.IntType(32)
_VOIDP = llvm_ir.IntType(8).as_pointer()


@intrinsic
def c_malloc(typingctx, nbytes):
    """``malloc(nbytes)`` as an int64 address (0: out of memory)."""
    sig = types.int64(types.int64)

    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(builder.module, llvm_ir.FunctionType(_VOIDP, [_I64]), "malloc")
        return builder.ptrtoint(builder.call(fn, [args[0]]), _I64)
    return sig, codegen


@intrinsic
def c_free(typingctx, address):
    """``free(address)``."""
    sig = types.void(types.int64)

    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(builder.module, llvm_ir.FunctionType(llvm_ir.VoidType(), [_VOIDP]),
                                            "free")
        builder.call(fn, [builder.inttoptr(args[0], _VOIDP)])
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def c_memcpy(typingctx, dst, src, nbytes):
    """``memcpy(dst, src, nbytes)`` on int64 addresses."""
    sig = types.void(types.int64, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        fnty = llvm_ir.FunctionType(_VOIDP, [_VOIDP, _VOIDP, _I64])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "memcpy")
        builder.call(fn, [builder.inttoptr(args[0], _VOIDP), builder.inttoptr(args[1], _VOIDP), args[2]])
        return context.get_dummy_value()
    return sig, codegen


def _indirect(ret: str, kinds: str):
    """``(sig, codegen)`` of a call through the C function address ``fn`` (the first argument, int64)
    with arguments ``kinds``: ``p`` an int64 address passed as ``void*``, ``i`` an int32; ``ret``
    ``"i32"`` (returns int) or ``"v"`` (void). The ``call_*`` intrinsics are its instances."""
    nb = {"p": types.int64, "i": types.int32}
    ll = {"p": _VOIDP, "i": _I32}
    sig = (types.int32 if ret == "i32" else types.void)(types.int64, *[nb[k] for k in kinds])
    fnty = llvm_ir.FunctionType(_I32 if ret == "i32" else llvm_ir.VoidType(), [ll[k] for k in kinds])

    def codegen(context, builder, signature, args):
        f = builder.inttoptr(args[0], fnty.as_pointer())
        r = builder.call(f, [builder.inttoptr(a, _VOIDP) if k == "p" else a for k, a in zip(kinds, args[1:])])
        return r if ret == "i32" else context.get_dummy_value()
    return sig, codegen


@intrinsic
def call_i32_pi(typingctx, fn, p, i):
    """``((int (*)(void*, int)) fn)(p, i)``: ``fn``, ``p`` int64 addresses, ``i`` int32."""
    return _indirect("i32", "pi")


@intrinsic
def call_i32_pii(typingctx, fn, p, i, j):
    """``((int (*)(void*, int, int)) fn)(p, i, j)`` (a sensor plugin's ``nsensordata``)."""
    return _indirect("i32", "pii")


@intrinsic
def call_i32_ppi(typingctx, fn, p, q, i):
    """``((int (*)(void*, void*, int)) fn)(p, q, i)``."""
    return _indirect("i32", "ppi")


@intrinsic
def call_v_p(typingctx, fn, p):
    """``((void (*)(const char*)) fn)(p)`` (e.g. ``mju_error`` with a message without ``%``)."""
    return _indirect("v", "p")


def external_consts(symbol: str, n: int):
    """``(array, intrinsic)``: an int64[n] array of this process, and an intrinsic that returns a
    pointer to it through the external symbol ``symbol`` (registered with LLVM here, before any code
    that uses it is compiled or loaded from numba's cache)."""
    arr = np.zeros(n, dtype=np.int64)
    llvm_binding.add_symbol(symbol, arr.ctypes.data)

    @intrinsic
    def _ptr(typingctx):
        sig = types.CPointer(types.int64)()

        def codegen(context, builder, signature, args):
            mod = builder.module
            try:
                gv = mod.get_global(symbol)
            except KeyError:
                gv = llvm_ir.GlobalVariable(mod, llvm_ir.ArrayType(_I64, n), name=symbol)
                gv.linkage = "external"
            return builder.bitcast(gv, context.get_value_type(types.CPointer(types.int64)))
        return sig, codegen
    return arr, _ptr


@intrinsic
def call_v_ppii(typingctx, fn, p, q, i, j):
    """``((void (*)(void*, void*, int, int)) fn)(p, q, i, j)`` (a plugin's ``compute``)."""
    return _indirect("v", "ppii")


@intrinsic
def call_v_ppi(typingctx, fn, p, q, i):
    """``((void (*)(void*, void*, int)) fn)(p, q, i)`` (a plugin's ``advance``)."""
    return _indirect("v", "ppi")
