"""Train a policy on ``arm1dof/stabilise`` through Gymnasium, and watch it with the muscles drawn.

The task: keep a ball upright on a one-segment arm driven by two antagonist muscles, through random
velocity kicks (thesis Experiment 2a as a control problem). The environment is the Gymnasium id
``musclesim/Arm1dofStabilise-v0``, so any Gymnasium agent can train on it. The agent here is the
cross-entropy method (CEM) on a linear feedback policy, written in a few lines of NumPy: the
standard deep-RL libraries (stable-baselines3, CleanRL) pull in PyTorch, a download of several hundred
MB, which is out of proportion for a tutorial; the environment loop below is the same for them
(``model = PPO("MultiInputPolicy", env).learn(...)``). ``--quick``: a few short episodes.
"""

# %%
# Make the environment. Importing ``musclesim.envs.gym`` registers the ids. Observations are a dict
# (joint angle and velocity, ball position, muscle states); the action is one excitation per muscle
# in [0, 1]. The Hill_simple muscle is the cheapest to simulate.
import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import musclesim.envs.gym  # noqa: F401  (registers the musclesim/... ids)

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--quick", action="store_true", help="a few short episodes (seconds)")
ap.add_argument("--out", type=Path, default=Path("tutorial-output/t4"), help="folder for the figures")
args = ap.parse_args()
args.out.mkdir(parents=True, exist_ok=True)

episode_s = 0.5 if args.quick else 2.0
env = gym.make("musclesim/Arm1dofStabilise-v0", muscle="hill_simple",
               task_kwargs={"time_limit": episode_s})
obs, info = env.reset(seed=0)
print("observation:", {k: v.shape for k, v in obs.items()})
print("action space:", env.action_space)

# %%
# **The policy**: excitation = clip(bias + W @ features, 0, 1), features = (angle from upright,
# angular velocity). 6 numbers. **CEM**: sample policies from a Gaussian, run one episode each,
# refit the Gaussian to the best quarter, repeat.
def features(obs):
    return np.array([obs["joint_angle"][0] - np.pi / 2, obs["joint_velocity"][0]])


def act(theta, obs):
    w, b = theta[:4].reshape(2, 2), theta[4:]
    return np.clip(b + w @ features(obs), 0.0, 1.0)


def episode_return(theta, seed):
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(act(theta, obs))
        total += reward
        done = terminated or truncated
    return total


rng = np.random.default_rng(0)
iters, pop = (2, 4) if args.quick else (6, 10)
mean, sd = np.array([0.0, 0.0, 0.0, 0.0, 0.2, 0.2]), np.array([2.0, 0.5, 2.0, 0.5, 0.1, 0.1])
history = []
for it in range(iters):
    thetas = mean + sd * rng.standard_normal((pop, mean.size))
    returns = np.array([episode_return(th, seed=1000 * it + i) for i, th in enumerate(thetas)])
    elite = thetas[np.argsort(returns)[-max(2, pop // 4):]]
    mean, sd = elite.mean(axis=0), elite.std(axis=0) + 0.02
    history.append(returns)
    print(f"iteration {it + 1}: mean return {returns.mean():6.2f}, best {returns.max():6.2f}")
final = np.mean([episode_return(mean, seed=s) for s in range(3)])
zero = np.mean([episode_return(np.zeros(6), seed=s) for s in range(3)])
print(f"learned policy: mean return {final:.2f} over 3 episodes (all muscles off: {zero:.2f}); "
      f"parameters {np.round(mean, 3)}")

# %%
# Read the learned return beside the do-nothing baseline printed with it: an episode ends (and stops
# earning reward) when the ball falls more than 0.15 m, while effort costs reward at every step. In
# ``--quick``'s 0.5 s episodes the ball has hardly started to fall, so doing nothing can score as
# well; the longer episodes of the full run are where feedback pays. Learning curve:
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(5, 3.2))
ax.plot(range(1, iters + 1), [h.mean() for h in history], "o-", label="population mean")
ax.plot(range(1, iters + 1), [h.max() for h in history], "s--", label="best")
ax.set_xlabel("CEM iteration")
ax.set_ylabel(f"return over {episode_s:g} s")
ax.legend()
fig.tight_layout()
fig.savefig(args.out / "learning_curve.png", dpi=110)
plt.close(fig)

# %%
# **Render it** with the muscles drawn, coloured by activation (grey = 0, red = 1):
# ``render_mode="rgb_array"`` makes ``env.render()`` return a frame. Three frames of one episode:
render_env = gym.make("musclesim/Arm1dofStabilise-v0", muscle="hill_simple", render_mode="rgb_array",
                      task_kwargs={"time_limit": episode_s})
obs, _ = render_env.reset(seed=7)
frames, done, k = [], False, 0
n_steps = int(round(episode_s / 0.01))
while not done:
    if k in (0, n_steps // 2, n_steps - 1):
        frames.append(render_env.render())
    obs, reward, terminated, truncated, _ = render_env.step(act(mean, obs))
    done, k = terminated or truncated, k + 1
render_env.close()
env.close()
import imageio.v2 as imageio

imageio.imwrite(args.out / "policy_frames.png", np.concatenate(frames, axis=1))
print(f"{len(frames)} frames of {frames[0].shape}; a whole video: musclesim render arm1dof-stabilise --policy MODULE:FUNCTION")
