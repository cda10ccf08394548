"""The mutation scope and its score per module (``make mutation``).

``--patterns`` prints :data:`SCOPE`, the functions mutmut runs (``mutmut run`` takes them
as patterns); with no option, reads ``mutmut results --all true`` on stdin and prints the
score per module of the mutants in the scope.

A mutant counts as caught when a test failed on it (``killed``), it hung past mutmut's
timeout, or the type checker refused it; as missed when it ``survived``, no test reached
its function (``no tests``) or its result was unclear (``suspicious``, ``segfault``).
Mutants not run (``skipped``, ``not checked``, an interrupted check) are counted apart and
make the run incomplete. Exits 1 when the whole score is below ``--minimum`` percent.
"""

from __future__ import annotations

import argparse
import fnmatch
import re
import sys
from collections import Counter, defaultdict

# The functions where a silent bug costs every training run or every reported interval
# (CONTRIBUTING.md, "Mutation testing"); mutmut's keys are module.x_function and
# module.xǁClassǁmethod. The paper's formulas (estimation/, correction/, the kernels) are
# pinned by their SPEC tests and are not here.
SCOPE: tuple[str, ...] = (
    # the env's task: spaces, reset, step (action clip, episode end), observation
    "envs.walk_env.xǁBipedWalkEnvǁ__init__",
    "envs.walk_env.xǁBipedWalkEnvǁreset",
    "envs.walk_env.xǁBipedWalkEnvǁstep",
    "envs.walk_env.xǁBipedWalkEnvǁ_observe",
    "envs.walk_env.xǁBipedWalkEnvǁ_drawn_seed",
    "envs.walk_env.xǁBipedWalkEnvǁ_scenario",
    "envs.rewards.*",
    "envs.observations.*",
    # the fall detector and the steps on plan (the progress reward)
    "envs.grading.x_torso_tilt",
    "envs.grading.x_relative_step",
    "envs.grading.xǁWalkGraderǁ*",
    # the policy's action into the correction
    "envs.correction_stage.x_planned_loading",
    "envs.correction_stage.xǁCorrectionStageǁcombine",
    "envs.correction_stage.xǁCorrectionStageǁneeds_action",
    "envs.correction_stage.xǁCorrectionStageǁuses_paper",
    "envs.correction_stage.xǁCorrectionStageǁanalytic",
    "envs.correction_stage.xǁResidualConfigǁ*",
    # the step and CoM actions (issue 21): the groups, their scales, the step commands
    "envs.actions.*",
    "envs.correction_stage.xǁCorrectionStageǁstep_residual",
    "envs.correction_stage.xǁCorrectionStageǁcom_residual",
    "envs.correction_stage.xǁCorrectionStageǁhas_stepper",
    "envs.stepping.xǁOnlinePlanǁcommand",
    "envs.stepping.xǁOnlinePlanǁ_hold_reference",
    "envs.stepping.xǁOnlinePlanǁnext_step",
    # the reported statistics
    "training.common.intervals.*",
    # model selection: validation, best/, the shipped run, the model a run directory means
    "training.rl.callbacks.x_validation_score",
    "training.rl.callbacks.x__best_score",
    "training.rl.callbacks.x__truncate_after",
    "training.rl.callbacks.xǁRunCallbacksǁ__init__",
    "training.rl.callbacks.xǁRunCallbacksǁvalidate",
    "training.rl.ship.x_best_validation",
    "training.rl.ship.x_ship",
    "training.rl.policy.x_model_directory",
    # checkpoints, resume, the saved normalisation at save, load and evaluation
    "training.rl.ppo.x_save_atomically",
    "training.rl.ppo.x_complete_checkpoint",
    "training.rl.ppo.x_worker_seed",
    "training.rl.ppo.x__read_rows",
    "training.rl.policy.xǁSavedPolicyǁ*",
    "training.rl.policy.x_policy_episode",
    # the ONNX export's folding of the normalisation and the clips
    "training.rl.export.x__actor_module",
)
CAUGHT = {"killed", "timeout", "caught by type check"}
MISSED = {"survived", "no tests", "suspicious", "segfault"}
LINE = re.compile(r"^\s*(?P<key>\S+?): (?P<status>.+?)\s*$")
MODULE = re.compile(r"^(?P<module>.+?)\.x[_ǁ]")  # mutmut's keys: module.x_function / .xǁClassǁ


def in_scope(key: str, sample: str = "") -> bool:
    """Whether mutant ``key`` (``module.x_function__mutmut_7``) is one of :data:`SCOPE`'s;
    with ``sample`` (digits, e.g. "37"), only those whose number ends in one of them: a
    systematic sample through each function's mutants, which mutmut numbers in source
    order."""
    function, _, number = key.rpartition("__mutmut_")
    if sample and number[-1:] not in sample:
        return False
    return any(fnmatch.fnmatchcase(function, pattern) for pattern in SCOPE)


def scores(lines: list[str], sample: str = "") -> dict[str, Counter[str]]:
    """Status counts per module (``caught``, ``missed``, ``not run``) of the scope's mutants."""
    by_module: dict[str, Counter[str]] = defaultdict(Counter)
    for line in lines:
        found = LINE.match(line)
        if found is None or not in_scope(found["key"], sample):
            continue
        module = MODULE.match(found["key"])
        name = module["module"] if module else found["key"]
        status = found["status"]
        kind = "caught" if status in CAUGHT else "missed" if status in MISSED else "not run"
        by_module[name][kind] += 1
    return dict(by_module)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minimum", type=float, default=95.0, help="percent, whole run")
    parser.add_argument("--patterns", action="store_true", help="print the scope for mutmut run")
    parser.add_argument(
        "--sample", default="", help="only mutants whose number ends in these digits (e.g. 37)"
    )
    args = parser.parse_args(argv)
    if not args.sample.isdigit() and args.sample:
        parser.error(f"--sample takes digits, got {args.sample!r}")
    if args.patterns:
        ending = f"[{args.sample}]" if args.sample else ""
        print(" ".join(f"'{pattern}__mutmut_*{ending}'" for pattern in SCOPE))
        return 0
    by_module = scores(sys.stdin.read().splitlines(), args.sample)
    if not by_module:
        print("no mutation results: run `mutmut run` first", file=sys.stderr)
        return 1
    total: Counter[str] = Counter()
    print(f"{'module':32} {'mutants':>8} {'caught':>7} {'missed':>7} {'not run':>8} {'score':>7}")
    for module in sorted(by_module):
        counts = by_module[module]
        total.update(counts)
        print(_row(module, counts))
    print(_row("all", total))
    judged = total["caught"] + total["missed"]
    score = 100.0 * total["caught"] / judged if judged else 0.0
    if total["not run"]:
        print(f"{total['not run']} mutants not run: the run is incomplete", file=sys.stderr)
    return 0 if score >= args.minimum else 1


def _row(name: str, counts: Counter[str]) -> str:
    judged = counts["caught"] + counts["missed"]
    score = f"{100.0 * counts['caught'] / judged:6.1f}%" if judged else "     -"
    mutants = judged + counts["not run"]
    return (
        f"{name:32} {mutants:8d} {counts['caught']:7d} {counts['missed']:7d} "
        f"{counts['not run']:8d} {score:>7}"
    )


if __name__ == "__main__":
    sys.exit(main())
