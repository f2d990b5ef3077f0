"""Huxley muscles on a MyoSuite model: ``musclesim.convert`` on myoElbow, against MuJoCo's own muscle.

MyoSuite's models use MuJoCo's built-in ``<muscle>``: a rigid tendon and fixed curve shapes.
``musclesim.convert`` (or ``musclesim convert IN.xml -o OUT.xml --kind huxley``) turns each of them
into a musclesim plugin muscle on the same spatial tendon, its parameters mapped from MuJoCo's
(force, optimal length from ``lengthrange`` and ``range``, tendon length, passive curve, time
constants; the mapping and what it cannot map: {doc}`/models`, "MuJoCo's muscle -> musclesim").
Here myoElbow (6 muscles, one elbow joint, MyoSuite's 2 ms step) runs with MuJoCo's muscle, with
Hill_expanded and with Huxley muscles under the same excitation of its elbow flexors. The models
come from MyoSuite's ``myo-sim`` package (``pip install --no-deps myo-sim==0.2.4``).
"""

# %%
# **Convert.** ``convert_with_report`` returns the new ``MjSpec`` and, per muscle, what it mapped,
# assumed and could not map (``musclesim convert`` prints the same lines).
import argparse
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import mujoco
import numpy as np

import musclesim
from musclesim.sim import plugin
from musclesim.sim.convert import convert_with_report, source_spec

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--quick", action="store_true", help="a shorter run")
ap.add_argument("--out", type=Path, default=Path("tutorial-output/t7"), help="folder for the model and figures")
args = ap.parse_args()
args.out.mkdir(parents=True, exist_ok=True)
try:
    import myo_sim
except ImportError:
    print("MyoSuite's models are not installed: pip install --no-deps myo-sim==0.2.4")
    sys.exit(0)

spec = source_spec("myoelbow")  # myo_sim.load_spec, its mesh folder made absolute so the XML can go anywhere
huxley_spec, report = convert_with_report(spec, "huxley")
print("\n".join(report[3].lines()))  # BIClong
(args.out / "myoelbow_huxley.xml").write_text(huxley_spec.to_xml())

# %%
# **Run.** The same excitation for all three: the flexors (biceps long and short head, brachialis)
# at 0.6 from 0.2 s, the extensors (triceps) at 0.05. ``ctrl`` is the excitation for MuJoCo's muscle
# and for the plugin muscles alike; the plugin sub-steps its muscles within MuJoCo's 2 ms step.
models = {"MuJoCo <muscle>": spec.compile(), "hill_expanded": musclesim.convert(spec, "hill_expanded").compile(),
          "huxley": huxley_spec.compile()}
T = 0.6 if args.quick else 1.5
flexors = ["BIClong", "BICshort", "BRA"]
runs = {}
for label, m in models.items():
    d = mujoco.MjData(m)
    ids = {m.actuator(i).name: i for i in range(m.nu)}
    n = int(round(T / m.opt.timestep))
    t, angle, force = np.zeros(n), np.zeros(n), np.zeros(n)
    for k in range(n):
        for name, i in ids.items():
            d.ctrl[i] = (0.6 if name in flexors else 0.05) if d.time >= 0.2 else 0.05
        mujoco.mj_step(m, d)
        t[k], angle[k], force[k] = d.time, np.degrees(d.qpos[0]), -d.actuator_force[ids["BIClong"]]
    if m.nplugin:
        plugin.check(m, d)  # raises if a muscle stopped
    runs[label] = (t, angle, force)
    print(f"{label:16s} elbow at {T:g} s: {angle[-1]:6.1f} deg, biceps long head {force[-1]:6.1f} N")

# %%
# **Compare.** Same parameters, different muscles: the converted ones pull through a compliant
# tendon (the model card's Thelen tendon, 6 % strain at F_max; override ``tendon="rigid"`` for a
# Hill muscle closer to MuJoCo's), their force-length curves differ in shape (MuJoCo's piecewise
# quadratic, a Gaussian here) and their activation time constants do not depend on activation.
fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.2))
for label, (t, angle, force) in runs.items():
    a1.plot(t, angle, label=label)
    a2.plot(t, force, label=label)
a1.set_xlabel("time (s)"); a1.set_ylabel("elbow angle (deg)"); a1.legend(fontsize=8)
a2.set_xlabel("time (s)"); a2.set_ylabel("biceps long head force (N)")
fig.tight_layout()
fig.savefig(args.out / "myoelbow_compare.png", dpi=100)
print(args.out / "myoelbow_compare.png")

# %%
# **See it.** The same conversion drives the pose environment of ``musclesim.envs.load_model``; a
# video of one of its episodes, the muscles' tendons coloured by activation, is one command:
# ``musclesim render --model myoelbow --muscle huxley --out elbow.mp4`` (random excitations, 2 s;
# ``--policy``, ``--duration``, ``--seed`` as for the bundled tasks). ``musclesim render
# myoelbow_compare`` puts MuJoCo's muscle and a converted kind side by side.
