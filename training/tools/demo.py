"""``biped demo``: the short end-to-end job on the shipped configs (README's first command).

1. the paper's INS on its test stand, in software (``biped ins-bench``, short profiles);
2. one programmed walk with the paper's corrector, realistic sensors, a frame saved
   (``biped walk``);
3. paper vs Kajita vs open-loop on the same disturbances (``biped evaluate``, a few short
   episodes of the flat scenario and the hard landing-error and tilted-tile levels);
4. a short PPO training run of a hybrid residual (``biped train``, a few thousand steps:
   the machinery, not a trained policy);
5. the shipped hybrid policy (``models/hybrid``) against paper-only on severe scenarios
   (``biped evaluate --model``), and against the analytic mode it walks over when that is
   not paper (the capture-point stepper, ``paper-step``, for a hybrid with the step
   channel), all on the robot the policy was trained on (``models/hybrid/configs``), when
   it is there.

After each comparison (3 and 5) the fall counts are printed with their Wilson intervals and
the paired counts against paper on the same episodes, and one line says what a few
episodes a scenario can tell (``training/experiments/fall_counts.py``): 2 episodes cannot tell 50 %
from 100 % falls.

Everything is written under ``--out`` (default ``runs/demo-<time>``).
"""

from __future__ import annotations

from pathlib import Path

from envs.resources import CONFIG_DIR, MODELS_DIR
from training.common.display import print_table
from training.experiments.evaluate import read_records
from training.experiments.fall_counts import episodes_per_scenario, fall_rows, what_n_allows
from training.rl.policy import trained_env_fields

SHIPPED_HYBRID = MODELS_DIR / "hybrid"
DEMO_TRAIN = CONFIG_DIR / "train" / "demo.yaml"


def trained_robot(model: Path) -> list[str]:
    """``--config-dir`` of the robot a shipped policy was trained on (``biped ship`` copies
    it beside the model), so that paper and the policy walk the same robot as in its
    experiment; none if the model dir has no copy."""
    configs = model / "configs"
    return ["--config-dir", str(configs)] if (configs / "robot.yaml").is_file() else []


def hybrid_base(model: Path) -> str:
    """The analytic mode a shipped hybrid's residual is added to (its run card's resolved
    env); ``paper`` for a card from before the base was a choice."""
    return str(trained_env_fields(model).get("hybrid_base") or "paper")


def print_fall_counts(episodes: Path) -> None:
    """An evaluation's falls per scenario and contender with their Wilson intervals, the
    paired counts against paper, and what its episodes per scenario can tell."""
    records = read_records(episodes)
    if not records:
        return
    print_table(
        "falls (95 % Wilson intervals; paired on the same seeds)",
        fall_rows(records),
        left=("scenario", "contender"),
    )
    print(what_n_allows(episodes_per_scenario(records)))


def demo_steps(out: Path, *, episodes: int, seconds: float) -> list[tuple[str, list[str]]]:
    """The demo's steps as (title, ``biped`` arguments): the INS stand, a walk, the analytic
    modes on the same disturbances, a short PPO run, and the shipped hybrid against paper
    on severe levels when ``models/hybrid`` is there; outputs under ``out``."""
    steps: list[tuple[str, list[str]]] = [
        ("1/5 the INS test stand (I1-I9), 20 s profiles", ["ins-bench", "--seconds", "20"]),
        (
            "2/5 one walk, paper mode, realistic sensors",
            ["walk", "--mode", "paper", "--no-phases", "--frame", str(out / "walk.png")],
        ),
        (
            "3/5 paper vs kajita vs open-loop on the same disturbances",
            [
                "evaluate",
                "--mode", "open-loop", "paper", "kajita",
                "--only", "flat", "landing_errors_hard", "tilted_tiles_hard",
                "--episodes", str(episodes),
                "--seconds", str(seconds),
                "--out", str(out / "evaluate"),
                "--plot", str(out / "evaluate.png"),
            ],
        ),
        (
            "4/5 a short PPO run: a hybrid residual on the paper's corrector (machinery only)",
            ["train", "--config", str(DEMO_TRAIN), "--out", str(out / "train")],
        ),
    ]  # fmt: skip
    if (SHIPPED_HYBRID / "model.zip").is_file():
        steps.append(
            (
                "5/5 the shipped hybrid policy against paper-only on severe disturbances",
                [
                    "evaluate", "--mode", *dict.fromkeys(["paper", hybrid_base(SHIPPED_HYBRID)]),
                    "--model", str(SHIPPED_HYBRID),
                    *trained_robot(SHIPPED_HYBRID),
                    "--suite", str(CONFIG_DIR / "scenarios" / "severe.yaml"),
                    "--only", "push_severe", "landing_errors_severe", "combined_severe",
                    "--episodes", str(episodes), "--out", str(out / "shipped"),
                ],
            )
        )  # fmt: skip
    return steps
