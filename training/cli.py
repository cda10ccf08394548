"""The ``biped`` command line: one subcommand per job, each in its own module of
:mod:`training.commands`.

Each command module defines ``add_arguments(parser)`` and ``run(args) -> int``; modules are
imported only when their command runs, so ``biped --help`` stays fast and a command's
heavy imports (MuJoCo, torch) cost nothing to the others. ``biped --version`` prints the
installed version; every command's ``--help`` shows each option's default
(:class:`HelpFormatter`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import select
import sys
from collections.abc import Sequence

from training.common.provenance import package_version


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends ``(default: X)`` to every option that has a default, help text or not.

    Options whose default is ``None`` or ``False`` (a flag) say in their help what leaving
    them out means, so nothing is added; list defaults are shown as they are typed.
    """

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        if (
            "%(default)" in text
            or not action.option_strings
            or default is None
            or default is False
            or default is argparse.SUPPRESS
        ):
            return action.help
        if isinstance(default, list | tuple):
            shown = " ".join(str(v) for v in default)
        else:
            shown = str(default)
        return f"{text} (default: {shown.replace('%', '%%')})".lstrip()


# command name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "ins-bench": ("training.commands.ins_bench", "the paper's INS test stand in software (I1-I9)"),
    "walk": ("training.commands.walk", "run the programmed walk once and print its figures"),
    "bench": ("training.commands.bench", "side-by-side speed benchmarks (bench sim)"),
    "calibrate": (
        "training.commands.calibrate",
        "identify the foot stiffness C (D9) from the model",
    ),
    "evaluate": ("training.commands.evaluate", "run a scenario suite and aggregate the figures"),
    "tune-baselines": (
        "training.commands.tune_baselines",
        "tune paper's and kajita's gains by one rule",
    ),
    "train": ("training.commands.train", "train a PPO residual (hybrid) or learned-only policy"),
    "compare": (
        "training.commands.compare",
        "train arms over seeds, compare them with the analytic modes",
    ),
    "sweep": (
        "training.commands.sweep",
        "Ray Tune trials over modes x seeds x config values, reported",
    ),
    "ship": (
        "training.commands.ship",
        "a run's best-validated policy as a self-contained model dir",
    ),
    "export": (
        "training.commands.export",
        "a trained policy as an ONNX graph (normalisation folded in)",
    ),
    "demo": ("training.commands.demo", "the short end-to-end demo on the shipped configs"),
}


def _usage() -> str:
    lines = ["usage: biped COMMAND [options]   (biped COMMAND --help for its options)", ""]
    lines += [f"  {name:<10} {help_text}" for name, (_, help_text) in COMMANDS.items()]
    lines += ["", "  --version  print the installed version and exit"]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0 if argv else 2
    if argv[0] == "--version":
        print(f"biped {package_version()}")
        return 0
    command, rest = argv[0], argv[1:]
    # headless rendering (--video, --frame) needs the GL backend chosen before mujoco loads
    os.environ.setdefault("MUJOCO_GL", "egl")
    if command not in COMMANDS:
        print(f"biped: unknown command {command!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    module_name, help_text = COMMANDS[command]
    module = importlib.import_module(module_name)
    parser = argparse.ArgumentParser(
        prog=f"biped {command}", description=help_text, formatter_class=HelpFormatter
    )
    module.add_arguments(parser)
    args = parser.parse_args(rest)
    try:
        return int(module.run(args) or 0)
    except (ValueError, FileNotFoundError) as err:
        # config and input errors already name what is wrong: no traceback for them
        print(f"biped {command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as interrupt:  # Ctrl-C: a traceback would tell nothing
        print(f"biped {command}: {str(interrupt) or 'interrupted'}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        if not _stdout_reader_gone():
            raise  # another pipe broke (a worker's): that is an error to see
        # `biped ... | head`: the reader has what it wanted; no second error at exit's flush
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


def _stdout_reader_gone() -> bool:
    """stdout is a pipe whose reading end is closed (poll reports an error on it)."""
    try:
        descriptor = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a file (captured, replaced)
        return False
    if not hasattr(select, "poll"):  # Windows: no poll on pipes
        return False
    poller = select.poll()
    poller.register(descriptor, select.POLLERR)
    return any(events & select.POLLERR for _, events in poller.poll(0))


if __name__ == "__main__":
    raise SystemExit(main())
