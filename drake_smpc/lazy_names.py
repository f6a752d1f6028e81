"""Public names a package imports on first use (PEP 562 ``__getattr__``),
so that importing the package, or one of its modules, loads no more than
it needs (``drake_smpc``, ``drake_smpc.config``)."""

from collections.abc import Callable
from importlib import import_module


def first_use_getattr(
    package: str, homes: dict[str, str]
) -> Callable[[str], object]:
    """The ``__getattr__`` of ``package`` whose public names are the keys of
    ``homes``, each imported from the module its value names."""

    def __getattr__(name: str) -> object:
        if name in homes:
            return getattr(import_module(homes[name]), name)
        raise AttributeError(f"module '{package}' has no attribute '{name}'")

    return __getattr__
