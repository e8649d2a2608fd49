"""The one home of slamfd's error types.

Library code raises these; only the CLI turns them into a one-line message and an exit code.
Every message names the problem: the file, the key path and the bad value where there is one.
"""

from __future__ import annotations


class SlamfdError(Exception):
    """Base of every error slamfd raises on bad input. The CLI prints ``str(err)`` on one line."""


class SceneError(SlamfdError, ValueError):
    """A scene (YAML file, family name or family parameter) is not valid."""


class SpecError(SlamfdError, ValueError):
    """A dataset spec, a preset name or a label rule is not valid."""


class DatasetError(SlamfdError):
    """A dataset file is missing, truncated, foreign, locked or otherwise unreadable."""


class InputError(SlamfdError, ValueError):
    """Detector input (a scan or a descriptor array) is not valid: NaN, inf, wrong shape."""


class SlamfdWarning(UserWarning):
    """Input slamfd accepts but that is likely not what was meant (a scene file without a trajectory).
    The CLI prints it as one ``warning:`` line."""


def key_error(source: str, path: str, value: object, problem: str) -> SceneError:
    """Build a :class:`SceneError` that names the file, the key path and the value.

    Examples
    --------
    >>> str(key_error("a.yaml", "static[2].radius", -1.0, "must be > 0"))
    'a.yaml: static[2].radius: must be > 0, but was -1.0'
    """
    return SceneError(f"{source}: {path}: {problem}, but was {short_repr(value)}")


#: The longest value an error message quotes, in characters.
QUOTE_LIMIT = 80


def short_repr(value: object, limit: int = QUOTE_LIMIT) -> str:
    """``repr(value)`` on one line of at most ``limit`` characters, in time bounded by the limit.

    Every error message that quotes a value the user gave uses it: a huge or deeply nested value (a YAML
    alias bomb, a 9x9 list) is shown by its start and ``...``, never expanded whole.

    Examples
    --------
    >>> short_repr(-1.0)
    '-1.0'
    >>> short_repr([[1, 2, 3, 4, 5, 6, 7, 8, 9]] * 9, limit=40)
    '[[1, 2, 3, 4, 5, 6, ...], [1, 2, 3, 4...'
    """
    import reprlib

    r = reprlib.Repr()
    r.maxlevel, r.maxlist, r.maxtuple, r.maxdict, r.maxset = 3, 6, 6, 4, 6
    r.maxstring, r.maxother, r.maxlong = limit, limit, limit
    try:
        text = " ".join(r.repr(value).split())
    except Exception:  # a repr that fails (an odd object): still a line
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def plural(n: int, noun: str, many: str | None = None) -> str:
    """``"1 sequence"``, ``"2 sequences"``: a count and its noun, in the singular for exactly one.

    Examples
    --------
    >>> plural(1, "sequence"), plural(3, "sequence"), plural(0, "family", "families")
    ('1 sequence', '3 sequences', '0 families')
    """
    return f"{n} {noun if n == 1 else (many or noun + 's')}"


def did_you_mean(name: object, valid) -> str:
    """The hint ``"did you mean 'x'? "`` for the valid name nearest ``name``, or ``""`` when none is near.

    Every unknown-key message of slamfd (scene, spec, label rule, sensor and detector config keys) puts
    it before the list of valid names.

    Examples
    --------
    >>> did_you_mean("match_rotaton", ["match_translation", "match_rotation_deg"])
    "did you mean 'match_rotation_deg'? "
    >>> did_you_mean("zzz", ["frames", "seed"])
    ''
    """
    import difflib

    close = difflib.get_close_matches(str(name), [str(v) for v in valid], n=1)
    return f"did you mean {close[0]!r}? " if close else ""
