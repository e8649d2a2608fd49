"""The ``slamfd`` command line: a thin dispatcher.

Each package contributes its subcommands through a ``commands`` module with a ``register(subparsers)``
function; every subcommand's handler takes the parsed arguments and calls one library function.

Start-up: a ``commands`` module imports nothing heavy at import time (its handlers import the library when
they run, the packages' ``__init__`` export lazily), so help and argument errors answer at once
(``benchmarks/startup.py``).

Errors: slamfd's own (:class:`slamfd.core.errors.SlamfdError`: bad input, a bad dataset), the usual I/O
errors and a missing optional package (:data:`EXTRAS`: an install hint) reach the user as one line on
stderr and exit code 2. Anything else is a bug: it shows its traceback, then a line saying so, and exits 1.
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
    "realdata.noisefit_commands",
    "detector.experiments.slameval_commands",
)

EXIT_ERROR = 2
EXIT_INTERRUPTED = 130
#: The exit code of a bug (an exception that is not slamfd's, an OS error or a missing extra).
EXIT_BUG = 1

#: The optional packages (pyproject.toml's extras): top-level module -> (what to install, the extra).
EXTRAS = {
    "evo": ("evo", "slam"),
    "kiss_icp": ("kiss-icp", "slam"),
    "rosbags": ("rosbags", "ros"),
    "dask": ("dask[distributed]", "distributed"),
    "distributed": ("dask[distributed]", "distributed"),
}


def install_hint(err: ModuleNotFoundError) -> str | None:
    """The one-line install hint for a missing optional package (:data:`EXTRAS`), or None for any other."""
    top = (err.name or "").partition(".")[0]
    if top not in EXTRAS:
        return None
    package, extra = EXTRAS[top]
    return f"this needs the optional package {package}, which is not installed: pip install 'slamfd[{extra}]'"


class _VersionAction(argparse.Action):
    """``--version``: the installed version, looked up only when asked (importlib.metadata is slow)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from importlib.metadata import PackageNotFoundError, version

        try:
            ver = version("slamfd")
        except PackageNotFoundError:  # running from a source tree that is not installed
            ver = "unknown"
        parser._print_message(f"slamfd {ver}\n", sys.stdout)
        parser.exit()


def build_parser(modules=COMMAND_MODULES) -> argparse.ArgumentParser:
    """The ``slamfd`` parser with the subcommands of ``modules`` (default: every command module).

    A command module that fails to import is an error (it is never skipped silently)."""
    parser = argparse.ArgumentParser(
        prog="slamfd",
        description="Scenario generator, labeled dataset factory and failure detector for 2D laser SLAM.",
    )
    parser.add_argument("--version", action=_VersionAction, help="show the version and exit")
    parser.add_argument(
        "--allow-external-shards",
        action="store_true",
        help="let a shard directory's manifest name shard files through symlinks that lead out of the "
        "directory (shards kept on another disk on purpose); refused by default",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in modules:
        importlib.import_module(name).register(sub)
    for command in sub.choices.values():  # every command shows its defaults the same way
        command.formatter_class = HelpFormatter
        command.set_defaults(out_kind=_out_kind(command))
    return parser


def _out_kind(command: argparse.ArgumentParser) -> str | None:
    """What a command's ``--out`` names, from its metavar and help: ``"dir"`` (a folder it creates),
    ``"file"`` (a file in an existing folder), or None (no ``--out``, or one the command checks itself)."""
    for action in command._actions:
        if action.dest != "out":
            continue
        words = f"{action.metavar or ''} {action.help or ''}".lower()
        if "dir" in words.split() or "folder" in words or "bag" in words.split():
            return "dir"
        if action.metavar in ("PATH", None):
            return None
        return "file"
    return None


def check_out(out, kind: str | None) -> None:
    """Refuse an ``--out`` that cannot be written, before any work: a file where a folder is asked for, a
    folder where a file is, or a file in a folder that does not exist."""
    from pathlib import Path

    from slamfd.core.errors import InputError

    if out is None or kind is None:
        return
    path = Path(out)
    if kind == "dir" and path.exists() and not path.is_dir():
        raise InputError(f"--out {out}: is a file, and this command writes a folder there")
    if kind == "file" and path.is_dir():
        raise InputError(f"--out {out}: is a folder, and this command writes a file there")
    if kind == "file" and not path.parent.is_dir():
        raise InputError(f"--out {out}: the folder {path.parent} does not exist")


def check_not_an_input(args) -> None:
    """Refuse an ``--out`` that is one of the command's own input files (any other argument naming an
    existing file), before any work: writing it would destroy the input (``scene-from-log LOG --out LOG
    --force``, ``fit-noise LOG --out LOG``)."""
    from pathlib import Path

    from slamfd.core.errors import InputError

    out = getattr(args, "out", None)
    if out is None or not Path(out).is_file():
        return
    target = Path(out).resolve()
    for name, value in vars(args).items():
        if name == "out":
            continue
        for item in value if isinstance(value, list) else [value]:
            if isinstance(item, (str, Path)) and str(item) and Path(item).is_file():
                if Path(item).resolve() == target:
                    raise InputError(f"--out {out}: is the input {item} itself; write to another file")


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
    if err.filename2 is not None:  # a rename: a temporary file's name means nothing to the user
        where = err.filename2 if ".tmp-" in str(where) else f"{where} -> {err.filename2}"
    return f"{where}: {reason}" if where else reason


#: The warning lines this command has shown (:func:`_show_warning` shows each once).
_SHOWN: set[str] = set()


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Show a warning as one ``slamfd: warning: ...`` line on stderr, without the source line, once a
    command: a scene file that a spec's sequences share is read for each of them, and the libraries'
    imports in between reset Python's own once-per-place record."""
    text = f"slamfd: warning: {message}"
    if text in _SHOWN:
        return
    _SHOWN.add(text)
    print(text, file=file or sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run ``slamfd`` with ``argv`` (default ``sys.argv[1:]``) and return the exit code."""
    import warnings

    _SHOWN.clear()
    with warnings.catch_warnings():  # restores the warning display on return
        warnings.showwarning = _show_warning
        argv = sys.argv[1:] if argv is None else list(argv)
        try:  # the packages load here (not at import time), so Ctrl-C while they do is one line too
            from slamfd.core.errors import SlamfdWarning

            warnings.simplefilter("default", SlamfdWarning)
            parser = build_parser()
            args = parser.parse_args(argv)
        except KeyboardInterrupt:  # Ctrl-C while the packages load: one line, no traceback
            print("slamfd: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        if not getattr(args, "func", None):
            parser.print_help()
            return EXIT_ERROR
        if not getattr(args, "allow_external_shards", False):
            return _run(args)
        from slamfd.core.dataset import EXTERNAL_SHARDS

        EXTERNAL_SHARDS["allowed"] = True
        try:
            return _run(args)
        finally:
            EXTERNAL_SHARDS["allowed"] = False


def _run(args) -> int:
    from slamfd.core.errors import SlamfdError

    try:
        check_out(getattr(args, "out", None), getattr(args, "out_kind", None))
        check_not_an_input(args)
        code = args.func(args)
    except BrokenPipeError:
        # whoever read our output went away (``slamfd info DATA | head``): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except SlamfdError as err:
        print(f"slamfd {args.command}: error: {' '.join(str(err).split())}", file=sys.stderr)  # one line
        return EXIT_ERROR
    except OSError as err:
        print(f"slamfd {args.command}: error: {_os_message(err)}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print(f"slamfd {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ModuleNotFoundError as err:
        hint = install_hint(err)
        if hint is None:
            return _bug(args.command)
        print(f"slamfd {args.command}: error: {hint}", file=sys.stderr)
        return EXIT_ERROR
    except Exception:
        return _bug(args.command)
    return int(code or 0)


def _bug(command: str) -> int:
    """Show the traceback of the exception being handled and a line saying it is a bug; the exit code."""
    import traceback

    traceback.print_exc()
    print(
        f"slamfd {command}: internal error (a bug in slamfd, not in your input): please report it "
        "with the traceback above",
        file=sys.stderr,
    )
    return EXIT_BUG


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
