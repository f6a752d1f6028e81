"""A robot's model file as Drake's ``Parser`` can take it.

Third-party descriptions carry what a simulation without contact does not
need and Drake cannot always use: collision meshes in formats Drake cannot
make convex (``.stl``, ``.dae``) and mesh files that are not shipped.
``usable_model_text`` drops those (one warning per model file) and makes
the remaining relative mesh paths absolute, so the text parses from a
string; a model that needs no change is parsed from its file.
"""

from __future__ import annotations

import functools
from pathlib import Path

from pydrake.multibody.parsing import PackageMap

from drake_smpc.arm.model_text import (
    Element,
    decoded,
    edited,
    elements,
    escaped,
)
from drake_smpc.config.arm import ArmDescription
from drake_smpc.errors import ConfigError, warn

# What Drake can make a convex hull of (a collision mesh of a rigid body).
COLLISION_MESH_SUFFIXES = (".obj", ".vtk", ".gltf")


def make_package_map(arm: ArmDescription) -> PackageMap:
    """The packages of ``arm.package_xml`` and ``arm.package_paths``."""
    packages = PackageMap.MakeEmpty()
    for xml in arm.package_xml:
        if not Path(xml).is_file():
            raise ConfigError(f"plant.arm.package_xml: not found: {xml}")
        _add_package(packages.AddPackageXml, "package_xml", xml)
    for name, folder in arm.package_paths.items():
        if not Path(folder).is_dir():
            raise ConfigError(
                f"plant.arm.package_paths.{name}: not a folder: {folder}"
            )
        _add_package(packages.Add, f"package_paths.{name}", name, folder)
    return packages


def _add_package(add, field: str, *arguments) -> None:
    try:
        add(*arguments)
    except RuntimeError as error:  # a bad package.xml, a name given twice
        first = (str(error).strip().splitlines() or ["?"])[0]
        raise ConfigError(f"plant.arm.{field}: {first}") from None


def resolve_url(url: str, packages: PackageMap, where: str) -> Path:
    """The file a ``package://`` (or ``model://``) URL names (ConfigError
    for an unknown package, naming ``where`` the URL came from)."""
    name, _, rest = url.split("://", 1)[1].partition("/")
    if not packages.Contains(name):
        known = sorted(packages.GetPackageNames())
        registered = (
            f" (the packages given are named: {', '.join(known)})"
            if known
            else ""
        )
        raise ConfigError(
            f"{where}: unknown package '{name}' in {url}; give its "
            "package.xml in plant.arm.package_xml or its folder in "
            f"plant.arm.package_paths{registered}"
        )
    try:
        return Path(packages.ResolveUrl(url))
    except RuntimeError:  # the file does not exist: say where it would be
        return Path(packages.GetPath(name)) / rest


def model_path(arm: ArmDescription, packages: PackageMap) -> Path:
    """The model file of ``arm`` (ConfigError if it does not exist)."""
    if arm.model_file.startswith("package://"):
        path = resolve_url(arm.model_file, packages, "plant.arm.model_file")
    else:
        path = Path(arm.model_file)
    if not path.is_file():
        raise ConfigError(f"plant.arm.model_file: not found: {path}")
    return path


def _mesh_references(found: list[Element]):
    """(element, kind, file name, holder) of every mesh of a URDF's or
    SDFormat's visuals and collisions: ``holder`` is the element whose
    attribute (URDF ``filename``) or text (SDFormat ``uri``) names it."""
    for element in found:
        if element.tag not in ("visual", "collision"):
            continue
        for geometry in element.children:
            for mesh in geometry.children if geometry.tag == "geometry" else []:
                if mesh.tag != "mesh":
                    continue
                if mesh.attributes.get("filename"):
                    yield element, mesh.attributes["filename"], mesh
                for uri in mesh.children:
                    if uri.tag == "uri" and uri.text.strip():
                        yield element, uri.text.strip(), uri


# URIs the package map resolves (SDFormat's model:// too).
PACKAGE_SCHEMES = ("package://", "model://")


def _mesh_file(name: str, folder: Path, packages: PackageMap, where: str):
    if name.startswith(PACKAGE_SCHEMES):
        return resolve_url(name, packages, where)
    path = Path(name.removeprefix("file://"))
    return path if path.is_absolute() else folder / path


def _unusable(kind: str, path: Path) -> str | None:
    """Why Drake cannot use this mesh (None if it can)."""
    if not path.is_file():
        return "missing"
    if kind == "collision" and path.suffix.lower() not in (
        COLLISION_MESH_SUFFIXES
    ):
        return path.suffix.lower()
    return None


def _sanitize(
    data: bytes, folder: Path, packages, path: Path
) -> tuple[bytes, list[str]]:
    """``data`` without its unusable meshes and with absolute mesh paths,
    every line kept where it was (``model_text.edited``); and one
    'kind (reason)' per mesh dropped."""
    dropped, edits = [], []
    for element, name, holder in _mesh_references(elements(data, path)):
        mesh = _mesh_file(name, folder, packages, str(path))
        reason = _unusable(element.tag, mesh)
        if reason is not None:
            edits.append((element.start, element.end, b""))
            dropped.append(f"{element.tag} ({reason})")
        elif not name.startswith(PACKAGE_SCHEMES):
            span = data[holder.start : holder.end]
            written = next(
                (
                    form
                    for form in (name.encode(), escaped(name).encode())
                    if form in span
                ),
                None,
            )
            if written is None:
                raise ConfigError(
                    f"{path}: cannot rewrite the mesh path '{name}' (write "
                    "it without character references)"
                )
            absolute = escaped(str(mesh)).encode()
            edits.append(
                (holder.start, holder.end, span.replace(written, absolute, 1))
            )
    return edited(data, edits), dropped


@functools.lru_cache(maxsize=32)
def _warn_dropped(path: Path, dropped: tuple[str, ...]) -> None:
    """One warning line per model file and process."""
    counts = {item: dropped.count(item) for item in dict.fromkeys(dropped)}
    listed = ", ".join(f"{n} {item}" for item, n in counts.items())
    why = []
    if any(item.startswith("collision") for item in dropped):
        why.append("the simulation has no contact")
    if any(item.startswith("visual") for item in dropped):
        why.append("the arm is drawn without them")
    warn(
        f"{path}: dropped meshes Drake cannot use: {listed} "
        f"({'; '.join(why)})"
    )


@functools.lru_cache(maxsize=32)
def _usable_text(path: Path, package_items: tuple, always: bool) -> str | None:
    packages = PackageMap.MakeEmpty()
    for name, folder in package_items:
        packages.Add(name, folder)
    data = path.read_bytes()
    text, dropped = _sanitize(data, path.parent, packages, path)
    if dropped:
        _warn_dropped(path, tuple(dropped))
    elif not always:  # parsed from its file, which Drake reads itself
        return None
    return decoded(text, path)


def usable_model_text(
    path: Path, packages: PackageMap, always: bool = False
) -> str | None:
    """The URDF or SDFormat text of ``path`` without the meshes Drake
    cannot use, with absolute mesh paths; None when the file parses as it
    is (unless ``always``), or is MJCF, which Drake's parser takes as it
    comes."""
    if path.suffix.lower() not in (".urdf", ".sdf"):
        return None
    items = tuple(
        (name, packages.GetPath(name)) for name in packages.GetPackageNames()
    )
    return _usable_text(path, tuple(sorted(items)), always)
