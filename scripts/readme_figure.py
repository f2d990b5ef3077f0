#!/usr/bin/env python3
"""The README's picture: a frame of the 2-DoF ball arm (thesis Exp 2b) with its six muscles drawn,
coloured by activation, from the Gymnasium environment's own renderer.

    python scripts/readme_figure.py [OUT.png]     (default docs/images/arm2dof.png; committed)

tests/test_docs.py runs it into a temporary file, so the committed picture is one this script makes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def make(out: Path, width: int = 480, height: int = 300) -> Path:
    """Render the frame and write it to ``out`` (PNG)."""
    import gymnasium as gym
    import imageio.v2 as imageio

    import musclesim.envs.gym  # noqa: F401  (registers the ids)

    env = gym.make("musclesim/Arm2dofStabilise-v0", muscle="hill_simple", render_mode="rgb_array",
                   render_width=width, render_height=height)
    try:
        env.reset(seed=2)
        # flexors more excited than extensors: the red-to-grey map shows the difference
        action = np.array([0.9, 0.1, 0.6, 0.05, 0.8, 0.2])[: env.action_space.shape[0]]
        for _ in range(5):
            env.step(action)
        frame = env.render()
    finally:
        env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(out, frame)
    return out


if __name__ == "__main__":
    print(make(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "images" / "arm2dof.png"))
