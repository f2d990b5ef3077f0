"""A Huxley muscle in plain MuJoCo: an engine plugin on a spatial tendon that wraps round the elbow.

After ``import musclesim`` the muscle kinds are MuJoCo engine plugins (``musclesim.huxley``,
``musclesim.hill_expanded``, ...): an MJCF model names them like any other actuator plugin,
``mujoco.MjModel.from_xml_path`` compiles it and ``mujoco.mj_step`` steps it. The muscle's state
lives in ``mjData.plugin_state``, so MuJoCo's own tools (``mj_getState``, ``mj_copyData``,
``mujoco.rollout``, ``mujoco.batch``) carry it. Here a forearm hangs from an elbow; a flexor on a
**spatial** tendon runs from above the elbow to the forearm, past a wrapping cylinder at the
elbow, and MuJoCo computes its length and moment arm. We hold the arm,
then stretch the muscle quickly by a small amount and compare Huxley's short-range stiffness (an
elastic force rise that outlasts the stretch) with Hill_expanded's viscous one. The plugin, its keys and its step rule: {doc}`/coupling`.
"""

# %%
# **The model.** One ``<actuator><plugin>`` per muscle, its parameters as ``<config>`` keys named
# as in the model card (SI units): ``f_max`` (N), ``l_ce_opt`` (m) and the plugin's own
# ``length_offset`` (m, added to the tendon's length: here the path is 0.26 m long, the MTC 0.32 m)
# and ``initial_activation`` (the isometric state that ``mj_resetData`` restores). The time step is
# 1 ms: the plugin sub-steps the muscle (``substeps="auto"``: Huxley in 0.5 ms steps, the largest within
# 1e-3 F_max of the converged solution; Hill_expanded by TR-BDF2 in one 1 ms step, more where its own
# error estimate asks).
import argparse
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import mujoco
import numpy as np

import musclesim  # noqa: F401  registers the musclesim.* plugins with MuJoCo
from musclesim.sim import plugin

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--quick", action="store_true", help="a shorter run")
ap.add_argument("--out", type=Path, default=Path("tutorial-output/t6"), help="folder for the model and figures")
args = ap.parse_args()
args.out.mkdir(parents=True, exist_ok=True)

XML = """<mujoco model="forearm_plugin">
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <extension><plugin plugin="musclesim.{kind}"/></extension>
  <worldbody>
    <light pos="0 -1 1" dir="0 1 -1"/>
    <camera name="side" pos="0.1 -0.9 0.05" xyaxes="1 0 0 0 0 1"/>
    <site name="origin" pos="0 0 0.25"/>
    <geom name="elbow_wrap" type="cylinder" size="0.02 0.02" zaxis="0 1 0" contype="0" conaffinity="0"/>
    <site name="side_site" pos="0.05 0 0"/>
    <body name="forearm">
      <joint name="elbow" type="hinge" axis="0 -1 0" damping="0.2"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.015" mass="1.2" contype="0" conaffinity="0"/>
      <site name="insertion" pos="0.05 0 0.02"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="flexor_path" width="0.004">
      <site site="origin"/><geom geom="elbow_wrap" sidesite="side_site"/><site site="insertion"/>
    </spatial>
  </tendon>
  <actuator>
    <plugin name="flexor" plugin="musclesim.{kind}" tendon="flexor_path">
      <config key="f_max" value="600"/><config key="l_ce_opt" value="0.26716"/>
      <config key="length_offset" value="{offset}"/><config key="initial_activation" value="0.3"/>
    </plugin>
  </actuator>
</mujoco>
"""
# the tendon's length at qpos = 0, from a model without the offset: the MTC starts at 0.32 m
probe = mujoco.MjModel.from_xml_string(XML.format(kind="huxley", offset=0.06))
pd = mujoco.MjData(probe)
mujoco.mj_forward(probe, pd)
offset = 0.32 - float(pd.ten_length[0])
for kind in ("huxley", "hill_expanded"):
    (args.out / f"forearm_{kind}.xml").write_text(XML.format(kind=kind, offset=repr(offset)))
print(f"tendon path at the start {pd.ten_length[0]:.4f} m, length_offset {offset:.4f} m")

# %%
# **Moment arm from MuJoCo.** The spatial tendon's moment arm is ``-d ten_length / d q`` (a central
# difference of MuJoCo's tendon length here). It changes with the angle, as a real flexor's does
# (MuJoCo computes the path; a fixed tendon would give one constant); the cylinder keeps the path
# from cutting through the elbow when the arm extends further than shown.
def path_length(q):
    pd.qpos[0] = q
    mujoco.mj_forward(probe, pd)
    return float(pd.ten_length[0])


angles = np.linspace(-0.6, 0.6, 7)
arms = [-(path_length(q + 1e-6) - path_length(q - 1e-6)) / 2e-6 for q in angles]
print("elbow angle (rad):", np.round(angles, 2))
print("moment arm (m):   ", np.round(arms, 4))

# %%
# **Hold, then a fast small stretch.** We hold the forearm still at ``qpos = 0`` for 0.5 s at
# excitation 0.3 (the joint is set each step: a prescribed-kinematics run through MuJoCo), then
# extend the elbow by 0.008 rad in 2 ms, which stretches the flexor by about 0.4 mm, and hold again.
# Both muscles' forces rise during the stretch. Hill_expanded's rise is viscous (its force-velocity
# relation): it follows the stretch velocity and is gone soon after the stretch stops. Huxley's is
# elastic, its attached cross-bridges are stretched (the short-range stiffness): the extra force
# stays after the stretch stops until they detach, tens of ms.
t_end = 0.6 if args.quick else 1.0
res = {}
for kind in ("huxley", "hill_expanded"):
    m = mujoco.MjModel.from_xml_path(str(args.out / f"forearm_{kind}.xml"))
    d = mujoco.MjData(m)
    d.ctrl[0] = 0.3
    view = plugin.MuscleView(m, d, "flexor")
    n = int(round(t_end / m.opt.timestep))
    t = np.arange(n + 1) * m.opt.timestep
    q = -0.008 * np.clip((t - 0.5) / 0.002, 0.0, 1.0)   # extending the elbow lengthens the flexor
    qd = np.gradient(q, m.opt.timestep)
    f, l = np.empty(n + 1), np.empty(n + 1)
    for k in range(n + 1):
        d.qpos[0], d.qvel[0] = q[k], qd[k]
        mujoco.mj_step(m, d)          # its first evaluation advances the muscle to t[k]
        f[k], l[k] = view.force, view.mtc_length
    i0 = np.searchsorted(t, 0.5)
    rise = {ms: f[np.searchsorted(t, 0.502 + ms / 1e3)] - f[i0] for ms in (0, 5, 10)}
    res[kind] = (t, f, l)
    print(f"{kind:14s} stretch {(l[-1] - l[i0]) * 1e3:.3f} mm; force rise at the end of the stretch "
          f"{rise[0]:5.1f} N, 5 ms later {rise[5]:5.1f} N, 10 ms later {rise[10]:4.1f} N "
          f"({view.substeps:.0f} muscle sub-steps per 1 ms step)")
    plugin.check(m, d)

fig, ax = plt.subplots(figsize=(6.5, 3.2))
for kind, (t, f, _) in res.items():
    ax.plot((t - 0.5) * 1e3, f, label=kind)
ax.set_xlim(-10, 40)
ax.set_xlabel("time from the stretch onset (ms)")
ax.set_ylabel("MTC force (N)")
ax.set_title("0.4 mm stretch in 2 ms through a spatial tendon")
ax.legend()
fig.tight_layout()
fig.savefig(args.out / "stretch.png", dpi=110)
plt.close(fig)

# %%
# **MuJoCo's tools see the muscle.** The state vector of ``mj_getState`` includes the plugin state,
# so a saved state continues exactly; a picture comes from musclesim's renderer, with the tendon
# drawn by MuJoCo and coloured by activation.
spec = mujoco.mjtState.mjSTATE_INTEGRATION
saved = np.empty(mujoco.mj_stateSize(m, spec))
mujoco.mj_getState(m, d, saved, spec)
d2 = mujoco.MjData(m)
mujoco.mj_setState(m, d2, saved, spec)
for dd in (d, d2):
    for _ in range(50):
        mujoco.mj_step(m, dd)
print("continued from a saved state, bit for bit:", np.array_equal(d.plugin_state, d2.plugin_state))
try:
    from musclesim.render.paths import colour_plugin_muscles
    from musclesim.render.renderer import Renderer

    with Renderer(m, width=320, height=240, camera="side", quality="fast") as r:
        colour_plugin_muscles(m, d)
        import imageio
        imageio.imwrite(args.out / "forearm.png", r.frame(d.qpos))
except Exception as exc:  # no offscreen OpenGL on this machine
    print(f"(no picture: {exc})")
