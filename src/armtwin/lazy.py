"""Package attributes imported on first use (PEP 562), so that importing a package loads only the submodules
whose names a caller takes: `from armtwin.trajectory import plan_program` does not load TOPP-RA or ruckig."""

from __future__ import annotations

import importlib
import sys
import types


class LazyPackage(types.ModuleType):
    """A package whose exports (name → submodule, in `__exports__`) are imported when first read."""

    def __getattr__(self, name: str):
        exports = self.__dict__["__exports__"]
        if name not in exports:
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(exports[name]), name)
        self.__dict__[name] = value
        return value

    def __setattr__(self, name: str, value) -> None:
        """The import system binds each loaded submodule on its package; an export of the same name (the
        function `quintic` of the module trajectory.quintic) keeps the name, as an eager import would leave it."""
        if isinstance(value, types.ModuleType) and name in self.__dict__["__exports__"]:
            return
        super().__setattr__(name, value)

    def __dir__(self) -> list[str]:
        return sorted({*self.__dict__, *self.__dict__["__exports__"]})


def lazy_exports(package: str, exports: dict[str, tuple[str, ...]]) -> None:
    """Make `package` (its `__name__`, called from its `__init__.py`) import each name of {submodule: names}
    from that submodule when first read."""
    module = sys.modules[package]
    module.__dict__["__exports__"] = {name: f"{package}.{sub}" for sub, names in exports.items() for name in names}
    module.__class__ = LazyPackage
