"""The ``slamfd`` command line: a thin dispatcher.

Each package contributes its subcommands through a ``commands`` module with a ``register(subparsers)``
function; every subcommand's handler takes the parsed arguments and calls one library function. Errors of
slamfd (:class:`slamfd.core.errors.SlamfdError`), and the usual I/O errors, reach the user as one line on
stderr
and a non-zero exit code, never as a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

#: Modules that contribute subcommands, in the order their commands are listed.
COMMAND_MODULES = (
    "scenes.commands",
    "simulator.commands",
    "simulator.dataset_commands",
    "detector.commands",
    "detector.learn.commands",
    "detector.experiments.commands",
    "detector.experiments.ablate_commands",
    "detector.experiments.quickstart_commands",
    "realdata.commands",
    "realdata.bag_commands",
    "detector.experiments.slameval_commands",
)

EXIT_ERROR = 2
EXIT_INTERRUPTED = 130


#: Commands whose module is loaded alone when the command line names them: ``slamfd generate`` then starts
#: without importing the detector and learning stack (scikit-learn, about a second on 2 cores).
FAST_COMMANDS = {
    "generate": "simulator.dataset_commands",
    "info": "simulator.dataset_commands",
    "relabel": "simulator.dataset_commands",
}


def _command_of(argv: list[str]) -> str | None:
    """The subcommand named by ``argv`` (its first argument when that is not an option), or None."""
    return argv[0] if argv and not argv[0].startswith("-") else None


def build_parser(modules=COMMAND_MODULES) -> argparse.ArgumentParser:
    """The ``slamfd`` parser with the subcommands of ``modules`` (default: every command module)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = version("slamfd")
    except PackageNotFoundError:  # running from a source tree that is not installed
        ver = "unknown"
    parser = argparse.ArgumentParser(
        prog="slamfd",
        description="Scenario generator, labeled dataset factory and failure detector for 2D laser SLAM.",
    )
    parser.add_argument("--version", action="version", version=f"slamfd {ver}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in modules:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as err:
            if err.name != name:
                raise
            continue  # that package has no commands yet
        module.register(sub)
    for command in sub.choices.values():  # every command shows its defaults the same way
        command.formatter_class = HelpFormatter
    return parser


class HelpFormatter(argparse.HelpFormatter):
    """Help that shows each option's default, ``(default: X)``, unless its text already says it or there
    is none (None, False: a switch)."""

    def _get_help_string(self, action) -> str:
        text = action.help or ""
        if "%(default)" in text or "default" in text.lower() or not action.option_strings:
            return text
        default = action.default
        if action.nargs == 0 or default is None or default is False or default is argparse.SUPPRESS:
            return text
        return f"{text} (default: %(default)s)"


def _os_message(err: OSError) -> str:
    """``FILE: reason`` of an OS error, without Python's ``[Errno N]``."""
    reason = err.strerror or str(err)
    where = err.filename if err.filename is not None else ""
    if err.filename2 is not None:
        where = f"{where} -> {err.filename2}"
    return f"{where}: {reason}" if where else reason


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Show a warning as one ``slamfd: warning: ...`` line on stderr, without the source line."""
    print(f"slamfd: warning: {message}", file=file or sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run ``slamfd`` with ``argv`` (default ``sys.argv[1:]``) and return the exit code."""
    import warnings

    with warnings.catch_warnings():  # restores the warning display on return
        warnings.showwarning = _show_warning
        argv = sys.argv[1:] if argv is None else list(argv)
        fast = FAST_COMMANDS.get(_command_of(argv))
        try:  # the packages load here (not at import time), so Ctrl-C while they do is one line too
            from slamfd.core.errors import SlamfdWarning

            warnings.simplefilter("default", SlamfdWarning)
            parser = build_parser((fast,) if fast else COMMAND_MODULES)
            args = parser.parse_args(argv)
        except KeyboardInterrupt:  # Ctrl-C while the packages load: one line, no traceback
            print("slamfd: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        if not getattr(args, "func", None):
            parser.print_help()
            return EXIT_ERROR
        return _run(args)


def _run(args) -> int:
    from slamfd.core.errors import SlamfdError

    try:
        code = args.func(args)
    except BrokenPipeError:
        # whoever read our output went away (``slamfd info DATA | head``): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except SlamfdError as err:
        print(f"slamfd {args.command}: error: {err}", file=sys.stderr)
        return EXIT_ERROR
    except OSError as err:
        print(f"slamfd {args.command}: error: {_os_message(err)}", file=sys.stderr)
        return EXIT_ERROR
    except ValueError as err:
        print(f"slamfd {args.command}: error: {err}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print(f"slamfd {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
