"""Train a Stable-Baselines3 agent on ``quadcatch/Catch-v0`` (or ``CatchStrategy-v0``) for a few
minutes on CPU, then evaluate it against the scripted strategy (the shipped controller) on the
same held-out throws, paired, with Wilson intervals; the model (``OUT/model.zip``), the training
log (``OUT/log/progress.csv``) and the evaluation (``OUT/eval.json``) are saved.

    python examples/train_sb3.py --minutes 5 --out out/sb3

Needs ``pip install "quadcatch[rl]"`` (gymnasium + stable-baselines3, which pulls torch).
What the defaults are and why: examples/README.md; the result of the 5-minute run:
docs/envs.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

try:
    import gymnasium
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import configure
except ImportError as exc:  # pragma: no cover - depends on the installed extras
    sys.exit(
        f'train_sb3.py needs gymnasium and stable-baselines3: pip install "quadcatch[rl]" ({exc})'
    )

import quadcatch.envs as qe
from quadcatch.envs.catch_env import rollout
from quadcatch.experiments.campaign import throw_seeds
from quadcatch.experiments.stats import mcnemar_exact, wilson_interval


class _WallClock(BaseCallback):
    """Stops the training after ``seconds`` of wall time."""

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds = seconds
        self.t0 = time.perf_counter()
        self.episodes = 0
        self.successes = 0

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            if "success" in info:
                self.episodes += 1
                self.successes += int(info["success"])
        return time.perf_counter() - self.t0 < self.seconds


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", choices=("catch", "strategy"), default="catch")
    p.add_argument("--minutes", type=float, default=5.0, help="training wall time (default 5)")
    p.add_argument("--timesteps", type=int, default=10**8, help="training steps at most")
    p.add_argument("--object", default="B", help="thrown object (A-D; default B)")
    p.add_argument("--frame-skip", type=int, default=10, help="Catch-v0 ticks per step")
    p.add_argument("--shaping", type=float, default=0.5, help="held-fraction reward weight")
    p.add_argument("--n-steps", type=int, default=1024, help="PPO rollout length")
    p.add_argument("--seed", type=int, default=0, help="training seed")
    p.add_argument("--eval-seed", type=int, default=2026, help="held-out campaign seed")
    p.add_argument("--eval-throws", type=int, default=20, help="held-out throws")
    p.add_argument("--out", type=Path, default=Path("out/sb3"), help="model and results folder")
    return p


def _train_env(args: argparse.Namespace) -> gymnasium.Env[Any, Any]:
    if args.env == "strategy":
        return gymnasium.make(qe.STRATEGY_ID, object_name=args.object, shaping=args.shaping)
    return gymnasium.make(
        qe.CATCH_ID,
        object_name=args.object,
        frame_skip=args.frame_skip,
        action_mode="residual",
        shaping=args.shaping,
    )


def _scripted(args: argparse.Namespace) -> tuple[gymnasium.Env[Any, Any], Any]:
    """The shipped strategy, through the environment: the scripted policy on Catch-v0, or the
    shipped parameters on CatchStrategy-v0."""
    if args.env == "strategy":
        env = gymnasium.make(qe.STRATEGY_ID, object_name=args.object)
        shipped = qe.CatchStrategyEnv.shipped_action()
        return env, lambda obs: shipped
    env = gymnasium.make(qe.CATCH_ID, object_name=args.object)
    return env, qe.ScriptedPolicy(env)


def _rate(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} = {100 * k / n:.0f} % [Wilson 95 %: {100 * lo:.0f}, {100 * hi:.0f}]"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = _parser().parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    env = _train_env(args)
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=args.n_steps,
        batch_size=min(64, args.n_steps),
        seed=args.seed,
        device="cpu",
        policy_kwargs={"log_std_init": -2.0},
        verbose=0,
    )
    # the training log beside the model (SB3's default is a fresh folder under the system's
    # temporary directory for every run)
    model.set_logger(configure(str(args.out / "log"), ["csv"]))
    clock = _WallClock(60.0 * args.minutes)
    model.learn(total_timesteps=args.timesteps, callback=clock)
    train_s = time.perf_counter() - clock.t0
    model.save(args.out / "model.zip")
    print(
        f"trained {model.num_timesteps} steps, {clock.episodes} throws in {train_s:.0f} s "
        f"({clock.successes} caught while training)",
        flush=True,
    )

    seeds = throw_seeds(args.eval_seed, args.eval_throws)
    scripted_env, scripted = _scripted(args)

    def agent(obs: np.ndarray) -> np.ndarray:
        action, _ = model.predict(obs, deterministic=True)
        return np.asarray(action)

    rows = []
    for s in seeds:
        a_info, _, _ = rollout(env, agent, s)
        b_info, _, _ = rollout(scripted_env, scripted, s)
        rows.append(
            {
                "seed": s,
                "agent": a_info["success"],
                "agent_reason": a_info["reason"],
                "scripted": b_info["success"],
                "scripted_reason": b_info["reason"],
            }
        )
    n = len(rows)
    k_agent = sum(r["agent"] for r in rows)
    k_script = sum(r["scripted"] for r in rows)
    agent_only = sum(r["agent"] and not r["scripted"] for r in rows)
    script_only = sum(r["scripted"] and not r["agent"] for r in rows)
    p = mcnemar_exact(agent_only, script_only)
    print(f"held-out throws: campaign seed {args.eval_seed}, {n} throws, object {args.object}")
    print(f"  agent    {_rate(k_agent, n)}")
    print(f"  scripted {_rate(k_script, n)}")
    print(f"  paired: agent only {agent_only}, scripted only {script_only}, McNemar p = {p:.3g}")
    summary = {
        "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "train": {
            "timesteps": int(model.num_timesteps),
            "throws": clock.episodes,
            "caught": clock.successes,
            "wall_s": train_s,
        },
        "eval": {"agent": k_agent, "scripted": k_script, "n": n, "mcnemar_p": p, "throws": rows},
    }
    (args.out / "eval.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    env.close()
    scripted_env.close()
    return summary


if __name__ == "__main__":
    main()
