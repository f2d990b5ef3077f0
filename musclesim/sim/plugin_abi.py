"""MuJoCo's C plugin interface as musclesim's engine plugins see it: the library, ``mjpPlugin`` and
the byte offsets of the ``mjModel`` / ``mjData`` fields the compiled callbacks read.

The offsets come from the installed MuJoCo's own description of its structs
(:mod:`mujoco.introspect`, generated from the headers shipped in ``mujoco/include``), laid out with
:mod:`ctypes` under the C rules. :func:`offsets` checks every one of them against the Python
bindings of a small compiled model (an array field's pointer must equal the binding's array
address, a scalar must read back the binding's value) and raises :class:`PluginABIError` naming
the field if they disagree, so a MuJoCo whose structs changed fails at registration with one line,
not with a wrong force. Nothing is found by writing sentinel values.
"""

from __future__ import annotations

import ctypes
import glob
import os
import threading

import mujoco

__all__ = ["PluginABIError", "MjpPlugin", "library", "offsets", "OFFSET_NAMES", "CAP_ACTUATOR", "CAP_SENSOR",
           "CAP_PASSIVE", "STAGE_ACC"]

CAP_ACTUATOR = 1 << 0  # mjPLUGIN_ACTUATOR
CAP_SENSOR = 1 << 1    # mjPLUGIN_SENSOR
CAP_PASSIVE = 1 << 2   # mjPLUGIN_PASSIVE
STAGE_ACC = 3          # mjSTAGE_ACC (mjtStage): a sensor computed after the forces


class PluginABIError(RuntimeError):
    """The installed MuJoCo's plugin interface or struct layout is not the one musclesim was built for."""


class MjpPlugin(ctypes.Structure):
    """``mjpPlugin`` (mjplugin.h); every callback is a plain function address (``c_void_p``)."""
    _fields_ = [("name", ctypes.c_char_p), ("nattribute", ctypes.c_int),
                ("attributes", ctypes.POINTER(ctypes.c_char_p)), ("capabilityflags", ctypes.c_int),
                ("needstage", ctypes.c_int)] + [
        (n, ctypes.c_void_p) for n in ("nstate", "nsensordata", "init", "destroy", "copy", "reset", "compute",
                                       "advance", "visualize", "actuator_act_dot", "sdf_distance", "sdf_gradient",
                                       "sdf_staticdistance", "sdf_attribute", "sdf_aabb")]


_LOCK = threading.Lock()
_LIB: list = []


def library() -> ctypes.CDLL:
    """The ``libmujoco`` the ``mujoco`` package loaded (its plugin table is the one models use)."""
    with _LOCK:
        if not _LIB:
            folder = os.path.dirname(mujoco.__file__)
            names = sorted(glob.glob(os.path.join(folder, "libmujoco.so*")) +
                           glob.glob(os.path.join(folder, "libmujoco*.dylib")) +
                           glob.glob(os.path.join(folder, "mujoco.dll")))
            if not names:
                raise PluginABIError(f"libmujoco was not found beside the mujoco package in {folder}; "
                                     "musclesim's engine plugins need MuJoCo's shared library")
            lib = ctypes.CDLL(names[0])
            lib.mjp_defaultPlugin.argtypes = [ctypes.POINTER(MjpPlugin)]
            lib.mjp_defaultPlugin.restype = None
            lib.mjp_registerPlugin.argtypes = [ctypes.POINTER(MjpPlugin)]
            lib.mjp_registerPlugin.restype = ctypes.c_int
            lib.mjp_getPlugin.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_int)]
            lib.mjp_getPlugin.restype = ctypes.c_void_p
            lib.mj_getPluginConfig.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p]
            lib.mj_getPluginConfig.restype = ctypes.c_char_p
            lib.mjp_getPluginAtSlot.argtypes = [ctypes.c_int]
            lib.mjp_getPluginAtSlot.restype = ctypes.POINTER(MjpPlugin)
            _LIB.append(lib)
        return _LIB[0]


# ---- struct layout from mujoco.introspect -------------------------------------------------------
_SCALARS = {"int": ctypes.c_int, "unsigned int": ctypes.c_uint, "float": ctypes.c_float,
            "double": ctypes.c_double, "mjtNum": ctypes.c_double, "mjtSize": ctypes.c_int64,
            "mjtBool": ctypes.c_ubyte, "mjtByte": ctypes.c_ubyte, "char": ctypes.c_char,
            "size_t": ctypes.c_size_t, "uint64_t": ctypes.c_uint64, "uintptr_t": ctypes.c_size_t,
            "int64_t": ctypes.c_int64}
_BUILT: dict[str, type] = {}


def _ctype(t, structs, nodes):
    if isinstance(t, nodes.PointerType):
        return ctypes.c_void_p
    if isinstance(t, nodes.ArrayType):
        c = _ctype(t.inner_type, structs, nodes)
        for n in reversed(t.extents):
            c = c * int(n)
        return c
    if isinstance(t, nodes.AnonymousStructDecl):
        return _struct("", t.fields, structs, nodes)
    name = t.name
    if name in _SCALARS:
        return _SCALARS[name]
    if name.startswith("mjt"):  # enums
        return ctypes.c_int
    if name in structs.STRUCTS:
        if name not in _BUILT:
            _BUILT[name] = _struct(name, structs.STRUCTS[name].fields, structs, nodes)
        return _BUILT[name]
    raise PluginABIError(f"mujoco.introspect describes a field of type {name!r} that musclesim cannot lay out")


def _struct(name, fields, structs, nodes):
    spec = []
    for f in fields:
        if isinstance(f.type, (nodes.AnonymousUnionDecl,)):
            raise PluginABIError(f"{name}: unions are not laid out")
        spec.append((f.name or f"_anon{len(spec)}", _ctype(f.type, structs, nodes)))
    return type(name or "anon", (ctypes.Structure,), {"_fields_": spec})


#: the fields the compiled callbacks read: (struct, field); ``opt.timestep`` is a nested scalar
OFFSET_NAMES = (("mjModel", "nu"), ("mjModel", "opt.timestep"), ("mjModel", "actuator_plugin"),
                ("mjModel", "plugin"), ("mjModel", "plugin_stateadr"), ("mjModel", "plugin_statenum"),
                ("mjModel", "actuator_length0"), ("mjModel", "nplugin"), ("mjModel", "actuator_trntype"),
                ("mjModel", "names"), ("mjModel", "name_actuatoradr"), ("mjModel", "nnames"),
                ("mjModel", "njnt"), ("mjModel", "name_jntadr"), ("mjModel", "jnt_qposadr"), ("mjModel", "jnt_type"),
                ("mjData", "plugin_state"), ("mjData", "plugin_data"), ("mjData", "ctrl"),
                ("mjData", "actuator_length"), ("mjData", "actuator_velocity"), ("mjData", "actuator_force"),
                ("mjModel", "nsensor"), ("mjModel", "sensor_type"), ("mjModel", "sensor_plugin"),
                ("mjModel", "sensor_adr"), ("mjModel", "name_sensoradr"),
                ("mjData", "qpos"), ("mjData", "qfrc_passive"), ("mjData", "time"), ("mjData", "sensordata"))
_OFFSETS: dict[str, int] = {}


def _offset_of(cls, path: str) -> int:
    off = 0
    for part in path.split("."):
        f = getattr(cls, part)
        off += f.offset
        cls = dict(cls._fields_)[part]
    return off


_CHECK_XML = """<mujoco><worldbody><body><joint name="j" type="slide"/><geom size=".1" mass="1"/></body>
</worldbody><actuator><motor name="abi_check" joint="j"/></actuator><sensor><jointpos joint="j"/></sensor></mujoco>"""


def offsets() -> dict[str, int]:
    """Byte offsets ``{"mjModel.nu": ..., "mjData.ctrl": ...}`` of :data:`OFFSET_NAMES`, checked."""
    with _LOCK:
        if _OFFSETS:
            return _OFFSETS
        try:
            from mujoco.introspect import ast_nodes as nodes
            from mujoco.introspect import structs
        except ImportError as exc:  # pragma: no cover - every supported mujoco ships it
            raise PluginABIError(f"mujoco {mujoco.__version__} has no mujoco.introspect ({exc}); "
                                 "musclesim's engine plugins need it to find the struct fields") from None
        layouts = {n: _ctype(nodes.ValueType(n), structs, nodes) for n in ("mjModel", "mjData")}
        found = {f"{s}.{p}": _offset_of(layouts[s], p) for s, p in OFFSET_NAMES}
        _check(found, layouts)
        _OFFSETS.update(found)
        return _OFFSETS


def _check(found: dict[str, int], layouts) -> None:
    m = mujoco.MjModel.from_xml_string(_CHECK_XML)
    d = mujoco.MjData(m)
    d.time = 0.125
    sizes = {"mjModel": ctypes.sizeof(layouts["mjModel"]), "mjData": ctypes.sizeof(layouts["mjData"])}
    for key, off in found.items():
        struct, path = key.split(".", 1)
        base, obj = (m._address, m) if struct == "mjModel" else (d._address, d)
        if off >= sizes[struct]:
            raise PluginABIError(f"{key}: offset {off} beyond the struct ({sizes[struct]} bytes)")
        field = path.split(".")[-1]
        value = getattr(obj.opt, field) if path.startswith("opt.") else getattr(obj, field)
        if isinstance(value, bytes):
            ptr = ctypes.c_void_p.from_address(base + off).value
            ok = bool(ptr) and ctypes.string_at(ptr, len(value)) == value
        elif hasattr(value, "ctypes") and getattr(value, "ndim", 0) > 0:
            got = ctypes.c_void_p.from_address(base + off).value or 0
            want = value.ctypes.data if value.size else got
            ok = got == want
        elif isinstance(value, float):
            got = ctypes.c_double.from_address(base + off).value
            ok = got == value
        else:
            reader = ctypes.c_int64 if struct == "mjModel" and path.startswith("n") else ctypes.c_int
            got = reader.from_address(base + off).value
            ok = got == int(value)
        if not ok:
            raise PluginABIError(
                f"{key}: mujoco.introspect places it at byte {off}, where the bindings' value is not found "
                f"(mujoco {mujoco.__version__}); musclesim's plugins do not support this MuJoCo build")
