"""The one YAML reader of slamfd: every scene file, spec, label rule, config and stored YAML attribute is
parsed here.

It is PyYAML's safe loader with three changes:

- ``1e-3``, ``1e308`` and ``1.0e308`` are floats (YAML 1.1 wants a dot and a signed exponent, and reads
  them as strings; people write them and mean numbers);
- a document larger than :data:`MAX_BYTES` is refused before it is parsed;
- a document whose nodes, with every alias expanded, number more than :data:`MAX_NODES` is refused before
  it is built (an alias bomb: nested anchors that expand to billions of values), and so is an alias that
  contains itself.

A refusal is a :class:`YAMLLimitError`, a :class:`yaml.YAMLError`, so a caller's ``except yaml.YAMLError``
turns it into its own one-line error.
"""

from __future__ import annotations

import re
from collections.abc import Hashable

import yaml

#: The largest YAML text read, in bytes (64 MiB: a scene of a million objects is well below it).
MAX_BYTES = 64 * 2**20
#: The most nodes a document may hold with its aliases expanded (scalars, lists and mappings alike).
MAX_NODES = 2_000_000

_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


class YAMLLimitError(yaml.YAMLError):
    """A YAML document refused for its size (bytes, or nodes with the aliases expanded)."""


class Loader(yaml.SafeLoader):
    """A safe loader that reads ``1e-3`` as a float and refuses documents beyond the size limits."""

    max_nodes = MAX_NODES

    def compose_document(self):
        """Compose the document, refusing one whose aliases expand past ``max_nodes`` nodes."""
        node = super().compose_document()
        _check_expanded_size(node, self.max_nodes)
        return node


class _StrictMappings:
    """Refuses duplicate keys and keys that are lists or mappings (mixed into a loader)."""

    def construct_mapping(self, node, deep=False):
        """Construct a mapping, refusing duplicate and unhashable keys."""
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, Hashable):  # [a]: 1 (PyYAML's own check comes after ours)
                raise yaml.constructor.ConstructorError(
                    "while reading a mapping",
                    node.start_mark,
                    f"found a key that is a {type(key).__name__}",
                    key_node.start_mark,
                )
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while reading a mapping",
                    node.start_mark,
                    f"found duplicate key {key!r}",
                    key_node.start_mark,
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


class StrictLoader(_StrictMappings, Loader):
    """:class:`Loader` that also refuses duplicate keys and keys that are lists or mappings (scene files)."""


Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789"))

# The same loaders on libyaml's parser (PyYAML's C extension), when PyYAML has it: the constructor and the
# resolver stay PyYAML's own Python classes, so a document gives the same objects, about six times
# faster (a 148 kB office scene file: 0.94 s -> 0.16 s). A document libyaml refuses is parsed again by the
# Python loader above, so that every error reads as it always did.
_C_PARSER = getattr(yaml, "CSafeLoader", None)
if _C_PARSER is not None:

    class _CLoader(_C_PARSER):
        max_nodes = MAX_NODES

        def get_single_node(self):
            node = super().get_single_node()
            _check_expanded_size(node, self.max_nodes)
            return node

    class _CStrictLoader(_StrictMappings, _CLoader):
        pass

    _CLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789"))


def _check_expanded_size(root, limit: int) -> None:
    """Refuse a node graph that holds more than ``limit`` nodes with its aliases expanded, or a cycle.

    The count is memoized per node, so it takes time linear in the number of distinct nodes."""
    if root is None:
        return
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        children = _children(node)
        if done:
            on_path.discard(key)
            total = 1 + sum(size[id(c)] for c in children)
            if total > limit:
                raise YAMLLimitError(
                    f"the YAML document holds more than {limit} values with its aliases expanded "
                    f"(an alias bomb?); slamfd reads at most {limit}"
                )
            size[key] = total
            continue
        if key in size:
            continue
        if key in on_path:
            raise YAMLLimitError("the YAML document has an alias that contains itself")
        on_path.add(key)
        stack.append((node, True))
        for c in children:
            if id(c) in on_path:
                raise YAMLLimitError("the YAML document has an alias that contains itself")
            if id(c) not in size:
                stack.append((c, False))


def _children(node) -> list:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def load(text, *, strict: bool = False):
    """Parse one YAML document (a ``str`` or ``bytes``) like ``yaml.safe_load``, with the changes above.

    Parameters
    ----------
    text : the YAML text.
    strict : also refuse duplicate keys and unhashable keys (what a scene file gets).

    Raises
    ------
    yaml.YAMLError
        Malformed YAML; :class:`YAMLLimitError` for a document beyond :data:`MAX_BYTES` or
        :data:`MAX_NODES`.
    """
    if text is None:
        return None
    size = len(text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text)
    if size > MAX_BYTES:
        raise YAMLLimitError(f"the YAML text has {size} bytes; slamfd reads at most {MAX_BYTES}")
    if _C_PARSER is not None:
        try:
            return yaml.load(text, Loader=_CStrictLoader if strict else _CLoader)  # noqa: S506 - a SafeLoader
        except YAMLLimitError:
            raise
        except yaml.YAMLError:
            pass  # the Python loader below gives the error (or, rarely, reads what libyaml refused)
    return yaml.load(text, Loader=StrictLoader if strict else Loader)  # noqa: S506 - a SafeLoader
