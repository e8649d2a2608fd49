"""Print pip constraints that pin every declared dependency to its floor (``name==floor``).

Reads ``pyproject.toml``: the runtime ``dependencies`` and the extras named on the command line
(default: ``test``). Extras that refer to slamfd itself (``slamfd[...]``) are skipped. A requirement
without a ``>=`` floor is an error: every dependency must declare the oldest version it works with,
and ``.ci/run`` installs exactly those versions to run the fast tests.

Usage: ``python .ci/min_constraints.py [EXTRA ...] > constraints.txt``
"""

import re
import sys
from pathlib import Path

import tomllib

REQ = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)(\[[^\]]*\])?\s*(.*)$")


def floor_constraint(requirement: str) -> str:
    """Return ``name==floor`` for a requirement such as ``"dask[distributed]>=2024.1"``.

    >>> floor_constraint("dask[distributed]>=2024.1")
    'dask==2024.1'
    >>> floor_constraint("numpy>=1.24,<3")
    'numpy==1.24'
    """
    match = REQ.match(requirement.split(";")[0])
    if match is None:
        raise ValueError(f"cannot read requirement {requirement!r}")
    name, _extras, spec = match.groups()
    floors = [part.strip()[2:].strip() for part in spec.split(",") if part.strip().startswith(">=")]
    if len(floors) != 1:
        raise ValueError(f"requirement {requirement!r} has no single '>=' floor")
    return f"{name}=={floors[0]}"


def main(argv: list[str]) -> int:
    """Print the constraints of the runtime dependencies and of the extras in ``argv[1:]``."""
    project = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["project"]
    extras = argv[1:] or ["test"]
    requirements = list(project["dependencies"])
    for extra in extras:
        requirements += project["optional-dependencies"][extra]
    seen = {}
    for requirement in requirements:
        if requirement.replace("_", "-").lower().startswith("slamfd"):
            continue
        constraint = floor_constraint(requirement)
        name = constraint.split("==")[0].replace("_", "-").lower()
        if seen.setdefault(name, constraint) != constraint:
            raise ValueError(f"{name} has two floors: {seen[name]} and {constraint}")
    print("\n".join(seen.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
