"""``musclesim.sensor``: a muscle's outputs as a MuJoCo sensor (``sensordata``), for the tools that
record sensors (``mujoco.rollout``, ``mujoco.batch``, dm_control observations)::

    <sensor>
      <plugin name="biceps_out" plugin="musclesim.sensor">
        <config key="actuator" value="biceps"/>
        <config key="quantities" value="force l_ce activation"/>
      </plugin>
    </sensor>

``actuator`` names a musclesim muscle (an ``<actuator><plugin>`` of a muscle kind); ``quantities``
are names of :data:`musclesim.sim.plugin_step.QUANTITIES` (``force``, ``f_ce``, ``f_pe``, ``f_se``,
``l_ce``, ``v_ce``, ``activation``, ``stiffness``, ``mtc_length``, ``mtc_velocity``, ``excitation``,
``substeps``, ``error``, ``slack``; SI units), separated by spaces: the sensor has one value per
name, in that order (default ``force``). MuJoCo computes it after the forces (``mjSTAGE_ACC``), so
``sensordata`` holds the values :class:`musclesim.sim.plugin.MuscleView` reads at the same moment.
Each sensor is its own plugin instance (the MJCF above; an ``<instance>`` shared by several sensors
is refused). A sensor costs one compiled call per sensor evaluation (once per ``mj_step`` under RK4,
whose later stages skip the sensors) and copies its values; it changes no muscle.
"""

from __future__ import annotations


import mujoco
import numpy as np

from musclesim.muscles import KINDS

from . import plugin_abi as abi
from . import plugin_mem as mem
from . import plugin_native as P
from .plugin_mem import ConfigError

__all__ = ["SENSOR", "KEYS", "nsensordata", "init"]

#: the pseudo-kind of the sensor plugin (plugin name ``musclesim.sensor``) and its config keys
SENSOR = "sensor"
KEYS = ("actuator", "quantities")
_SENS_PLUGIN = int(mujoco.mjtSensor.mjSENS_PLUGIN)  # its value changes between MuJoCo versions
_MUSCLE_PLUGINS = {f"musclesim.{k}" for k in KINDS}


def _config(m: int, instance: int, key: str) -> str:
    v = abi.library().mj_getPluginConfig(m, instance, key.encode())
    return v.decode("utf-8", "replace").strip() if v else ""


def _quantities(m: int, instance: int) -> list[int]:
    from .plugin_step import QUANTITIES  # not at import: it loads the kernels' module

    text = _config(m, instance, "quantities")
    names = (text or "force").split()
    bad = [q for q in names if q not in QUANTITIES]
    if bad:
        raise ConfigError(f"key 'quantities' = '{text}': unknown {', '.join(repr(b) for b in bad)}; "
                          f"allowed: {', '.join(QUANTITIES)}")
    return [QUANTITIES[q] for q in names]


def _sensors_of(m: int, instance: int) -> list[int]:
    o = abi.offsets()
    n = mem.count(m, "nsensor")
    types = mem.i32_array(m, o["mjModel.sensor_type"], n)
    plug = mem.i32_array(m, o["mjModel.sensor_plugin"], n)
    ids = [i for i in range(n) if int(types[i]) == _SENS_PLUGIN and int(plug[i]) == instance]
    if len(ids) != 1:
        raise ConfigError(f"plugin instance {instance} serves {len(ids)} sensors; give each musclesim.sensor "
                          "its own (a <sensor><plugin plugin=\"musclesim.sensor\"> with its own <config>)")
    return ids


def _fail(m: int, instance: int, message: str, sensor_id: int | None = None) -> int:
    try:
        sid = _sensors_of(m, instance)[0] if sensor_id is None else sensor_id
        name = mem.name_at(m, "name_sensoradr", "nsensor", sid)
        who = f"musclesim.sensor '{name}'" if name else f"musclesim.sensor #{sid}"
    except Exception:
        who = f"musclesim.sensor (plugin instance {instance})"
    return mem.fail(f"{who}: {message}")


def nsensordata(m: int, instance: int, sensor_id: int) -> int:
    """MuJoCo's ``nsensordata``: the number of values (the compile fails on a bad config)."""
    try:
        return len(_quantities(m, instance))
    except ConfigError as exc:
        return _fail(m, instance, str(exc), sensor_id)
    except Exception as exc:  # never let an exception cross into MuJoCo
        return _fail(m, instance, f"internal error: {type(exc).__name__}: {exc}", sensor_id)


def _muscle_of(m: int, name: str) -> tuple[int, int]:
    """(actuator id, plugin instance) of the musclesim muscle actuator ``name``."""
    o = abi.offsets()
    nu = mem.count(m, "nu")
    act = next((a for a in range(nu) if mem.name_at(m, "name_actuatoradr", "nu", a) == name), None)
    if act is None:
        raise ConfigError(f"key 'actuator' = '{name}': no actuator of that name")
    inst = int(mem.i32_array(m, o["mjModel.actuator_plugin"], nu)[act])
    plugin = b""
    if inst >= 0:
        slot = int(mem.i32_array(m, o["mjModel.plugin"], mem.count(m, "nplugin"))[inst])
        plugin = abi.library().mjp_getPluginAtSlot(slot).contents.name or b""
    if plugin.decode() not in _MUSCLE_PLUGINS:
        raise ConfigError(f"key 'actuator' = '{name}': not a musclesim muscle (an <actuator><plugin> of a muscle "
                          "kind)")
    return act, inst


def init(m: int, d: int, instance: int) -> int:
    """MuJoCo's ``init`` of a sensor instance: hang its sensor block on ``plugin_data`` (the compiled
    ``compute`` reads it, :mod:`.plugin_native`; it finds the muscle's state block at its first call)."""
    try:
        slots = _quantities(m, instance)
        sid = _sensors_of(m, instance)[0]
        name = _config(m, instance, "actuator")
        if not name:
            raise ConfigError("missing config key 'actuator' (the name of a musclesim muscle actuator)")
        act, minst = _muscle_of(m, name)
        adr = int(mem.i32_array(m, abi.offsets()["mjModel.sensor_adr"], mem.count(m, "nsensor"))[sid])
        words = P.I_N + P.SB_SLOTS + len(slots)
        buf = np.zeros(words, dtype=np.int64)
        buf[P.I_NM], buf[P.I_BYTES], buf[P.I_NSTATE], buf[P.I_SENS] = 0, 8 * words, 0, P.I_N
        sb = buf[P.I_N:]
        sb[P.SB_N], sb[P.SB_ADR], sb[P.SB_ACT], sb[P.SB_INST], sb[P.SB_SOFF] = len(slots), adr, act, minst, -1
        sb[P.SB_SLOTS:P.SB_SLOTS + len(slots)] = slots
        return mem.install(d, instance, buf.view(np.float64))
    except ConfigError as exc:
        return _fail(m, instance, str(exc))
    except Exception as exc:
        return _fail(m, instance, f"internal error: {type(exc).__name__}: {exc}")
