"""Package attributes imported on first use (PEP 562), so that importing a light submodule of a package
(a ``commands`` module, the pytest plugin) does not load the package's heavy parts (numba, scikit-learn,
shapely, matplotlib).

Usage, as the last statement of a package's ``__init__``::

    from slamfd.core.lazy import lazy_exports

    lazy_exports(__name__, {"make_scene": ".registry", "Scene": ".model"})

``from scenes import make_scene`` then imports :mod:`scenes.registry` at that moment, and ``import scenes``
alone imports nothing more.
"""

from __future__ import annotations

import importlib
import sys
import types
from importlib.util import resolve_name


class LazyPackage(types.ModuleType):
    """A package module whose exports (``_lazy_exports``: name -> module) are imported on first access.

    An export named like a submodule (``simulator.simulate``, the function, defined in the module
    :mod:`simulator.simulate`; ``detector.describe``, the function of :mod:`detector.descriptors`, beside
    the module :mod:`detector.describe`) stays the export when that submodule is imported: the import
    system's binding of the submodule to the package is turned into the binding of the export.
    """

    def __getattr__(self, name: str):
        exports = self.__dict__.get("_lazy_exports", {})
        if name not in exports:
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(exports[name], self.__name__), name)
        self.__dict__[name] = value
        return value

    def __setattr__(self, name: str, value) -> None:
        exports = self.__dict__.get("_lazy_exports", {})
        if (
            name in exports
            and isinstance(value, types.ModuleType)
            and value.__name__ == f"{self.__name__}.{name}"
        ):
            # the import system binds a submodule named like an export: the name stays the export
            source = sys.modules.get(resolve_name(exports[name], self.__name__))
            if source is None or not hasattr(source, name):
                self.__dict__.pop(name, None)  # __getattr__ imports the export on first use
                return
            value = getattr(source, name)
        super().__setattr__(name, value)

    def __dir__(self) -> list[str]:
        return sorted(set(self.__dict__) | set(self.__dict__.get("_lazy_exports", {})))


def lazy_exports(package: str, exports: dict[str, str]) -> None:
    """Make the public names ``exports`` of ``package`` import their modules on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__`` (the package must be importing: it is in ``sys.modules``).
    exports : dict of str to str
        Public name -> the module that defines it, relative to ``package`` (``".registry"``) or absolute.
    """
    module = sys.modules[package]
    module.__dict__["_lazy_exports"] = dict(exports)
    module.__class__ = LazyPackage
