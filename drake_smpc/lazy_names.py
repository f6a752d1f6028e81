"""Public names a package imports on first use (PEP 562 ``__getattr__``),
so that importing the package, or one of its modules, loads no more than
it needs (``drake_smpc``, ``drake_smpc.config``)."""

from collections.abc import Callable
from importlib import import_module
from importlib.util import find_spec
from types import ModuleType


def first_use_names(
    package: str, homes: dict[str, str]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` of ``package``, whose public names
    are the keys of ``homes``, each imported from the module its value
    names; any other name that is a module of ``package`` is imported as
    such (``drake_smpc.config.loading``)."""
    namespace = import_module(package).__dict__

    def __getattr__(name: str) -> object:
        if name in homes:
            return getattr(import_module(homes[name]), name)
        if name.isidentifier() and not name.startswith("_"):
            spec = find_spec(f"{package}.{name}")
            if spec is not None and spec.origin is not None:  # no data folder
                return import_module(f"{package}.{name}")
        raise AttributeError(f"module '{package}' has no attribute '{name}'")

    def __dir__() -> list[str]:
        loaded = (
            name
            for name, value in namespace.items()
            if isinstance(value, ModuleType)
            and value.__name__ == f"{package}.{name}"
        )
        return sorted({*homes, *loaded})

    return __getattr__, __dir__
