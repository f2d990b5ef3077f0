"""The mapping check of ``musclesim convert`` on every muscle of MyoSuite's models (myo-sim).

    python bench/bench_convert_check.py [--no-save]

For each installed model and each near-rigid tendon of :data:`musclesim.sim.convert_check.TENDONS`
(musclesim's rigid tendon; a compliant one at 1e-4 strain at F_max), every MuJoCo muscle is
converted to ``hill_expanded`` and compared with MuJoCo's own (``check_mapping``): the force at
MuJoCo's optimal actuator length against F0, the shift of the active peak in L0, and the largest
difference of the isometric force-length curves (active + passive, full activation) over the
lengthrange in F0. Writes ``bench/results/bench_convert_check.json`` (table ``mapping``, quoted by
docs/models.md) and the figure ``docs/images/convert_force_length.png`` (the worst and the median
muscle of each model, rigid tendon).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import markdown_table, save  # noqa: E402

import musclesim  # noqa: E402,F401
from musclesim.sim.convert import mujoco_muscles  # noqa: E402
from musclesim.sim.convert_check import CURVE_BOUND, TENDONS, check_mapping  # noqa: E402

MODELS = ("myoelbow", "myoelbow_2dof", "myohand", "myoarm", "myolegs", "myofullbody")
FIGURE = Path(__file__).resolve().parent.parent / "docs" / "images" / "convert_force_length.png"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-save", action="store_true")
    a = ap.parse_args(argv)
    import myo_sim

    results, rows, panels = {}, [], []
    for name in MODELS:
        model = myo_sim.load_spec(name).compile()
        muscles = mujoco_muscles(model)
        for tendon in sorted(TENDONS):
            every = [check_mapping(mm, tendon) for mm in muscles]
            checks = [c for c in every if c.shift == 0]  # the others' curves were moved (model card)
            moved = [c for c in every if c.shift > 0]
            fe = np.array([c.force_error for c in checks])
            ps = np.array([c.peak_shift for c in checks])
            ce = np.array([c.curve_error for c in checks])
            worst = checks[int(np.argmax(ce))]
            results[f"{name}/{tendon}"] = {"muscles": len(checks), "force_error_max": float(fe.max()),
                                            "peak_shift_max": float(ps.max()), "curve_error_max": float(ce.max()),
                                            "curve_error_median": float(np.median(ce)), "worst": worst.name,
                                            "moved": {c.name: c.shift for c in moved}}
            rows.append([f"`{name}`", f"{len(checks)} + {len(moved)}", tendon, f"{fe.max():.1e}", f"{ps.max():.1e}",
                         f"{np.median(ce):.3f}", f"{ce.max():.3f} ({worst.name})"])
            if tendon == "rigid" and name != "myoelbow_2dof":
                median = checks[int(np.argsort(ce)[len(ce) // 2])]
                panels.append((name, worst, median))
        print(f"{name}: {len(muscles)} muscles", flush=True)
    table = markdown_table(["model", "muscles checked + moved", "tendon", "force error at l* (F0)", "peak shift (L0)",
                            "curve difference, median (F0)", "curve difference, largest (F0, muscle)"], rows)
    table += (f"\n\nConverted `hill_expanded` against MuJoCo's muscle, full activation, zero velocity; rigid: "
              f"musclesim's rigid tendon, stiff: compliant at 1e-4 strain at F_max. The tests assert force error and "
              f"peak shift <= 0.01 and the curve difference <= {CURVE_BOUND} F0. Moved: muscles whose curve the "
              f"conversion moved because the model reaches lengths where MuJoCo's normalisation gives a fibre "
              f"shorter than 0.05 L0 (not checked; listed in the JSON).")
    print(table)
    if not a.no_save:
        save("bench_convert_check", results, tables={"mapping": table})
        _figure(panels)
    return 0


def _figure(panels) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(panels), figsize=(3.2 * len(panels), 5.6), squeeze=False)
    for col, (name, worst, median) in enumerate(panels):
        for row, (c, what) in enumerate(((median, "median"), (worst, "largest"))):
            ax = axes[row, col]
            f0 = max(c.force_mujoco.max(), c.force.max())
            x = (c.lengths - c.lengths[0]) / (c.lengths[-1] - c.lengths[0])
            ax.plot(x, c.force_mujoco, "k-", label="MuJoCo <muscle>")
            ax.plot(x, c.force, "C3--", label="converted hill_expanded")
            ax.set_title(f"{name} {c.name}\n({what} difference {c.curve_error:.2f} F0)", fontsize=8)
            ax.set_ylim(0, 1.1 * f0)
            ax.tick_params(labelsize=7)
            if col == 0:
                ax.set_ylabel("isometric force at a = 1 (N)", fontsize=8)
            if row == 1:
                ax.set_xlabel("position in lengthrange (0 - 1)", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=110)
    print(FIGURE)


if __name__ == "__main__":
    sys.exit(main())
