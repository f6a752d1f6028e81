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
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

from pydrake.multibody.parsing import PackageMap

from drake_smpc.config.arm import ArmDescription
from drake_smpc.errors import ConfigError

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
        raise ConfigError(
            f"{where}: unknown package '{name}' in {url}; give its "
            "package.xml in plant.arm.package_xml or its folder in "
            "plant.arm.package_paths"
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


def _mesh_references(root: ElementTree.Element):
    """(element, parent, kind, holder, attribute) of every mesh of a
    URDF's or SDFormat's visuals and collisions: ``holder`` carries the
    file name, in ``attribute`` (URDF) or as text (SDFormat, None)."""
    for kind in ("visual", "collision"):
        for parent in root.iter():
            for element in parent.findall(kind):
                urdf_mesh = element.find("geometry/mesh")
                if urdf_mesh is not None and urdf_mesh.get("filename"):
                    yield element, parent, kind, urdf_mesh, "filename"
                sdf_uri = element.find("geometry/mesh/uri")
                if sdf_uri is not None and sdf_uri.text:
                    yield element, parent, kind, sdf_uri, None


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


def _sanitize(root, folder: Path, packages, where: str) -> list[str]:
    """Drops the unusable meshes of ``root`` and makes relative mesh paths
    absolute, in place; returns one 'kind (reason)' per mesh dropped."""
    dropped = []
    for element, parent, kind, holder, attribute in list(
        _mesh_references(root)
    ):
        name = holder.get(attribute) if attribute else holder.text.strip()
        path = _mesh_file(name, folder, packages, where)
        reason = _unusable(kind, path)
        if reason is not None:
            parent.remove(element)
            dropped.append(f"{kind} ({reason})")
        elif not name.startswith(PACKAGE_SCHEMES):
            if attribute:
                holder.set(attribute, str(path))
            else:
                holder.text = str(path)
    return dropped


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
    print(
        f"warning: {path}: dropped meshes Drake cannot use: {listed} "
        f"({'; '.join(why)})",
        file=sys.stderr,
    )


@functools.lru_cache(maxsize=32)
def _usable_text(path: Path, package_items: tuple, always: bool) -> str | None:
    packages = PackageMap.MakeEmpty()
    for name, folder in package_items:
        packages.Add(name, folder)
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise ConfigError(f"{path}: not valid XML: {error}") from None
    dropped = _sanitize(root, path.parent, packages, str(path))
    if dropped:
        _warn_dropped(path, tuple(dropped))
    elif not always:
        return None
    return ElementTree.tostring(root, encoding="unicode")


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
