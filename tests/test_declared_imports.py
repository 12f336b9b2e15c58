"""Every package fcbt's code imports is declared in pyproject.toml (robosuite alone on purpose not: pip cannot
resolve its declared requirements together with lerobot's, so setup.sh installs it from the lock)."""

import ast
import re
import sys
import tomllib
from importlib.metadata import distributions, packages_distributions
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOT_DECLARED_ON_PURPOSE = {"robosuite"}


def _normalised(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def imported_modules() -> dict[str, set[str]]:
    """The top-level modules fcbt's code imports, each with the files that import it."""
    found: dict[str, set[str]] = {}
    for path in (ROOT / "fcbt").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split(".")[0], set()).add(str(path.relative_to(ROOT)))
    return found


def module_owners() -> dict[str, list[str]]:
    """The distributions that install each top-level module, those installed beneath a folder of their own
    (rerun-sdk's ``rerun_sdk/rerun``, put on the path by a .pth file) included."""
    owners = {module: list(names) for module, names in packages_distributions().items()}
    for distribution in distributions():
        for file in distribution.files or []:
            if file.name == "__init__.py" and len(file.parts) == 3:
                owners.setdefault(file.parts[1], []).append(distribution.metadata["Name"])
    return owners


def declared_distributions() -> set[str]:
    """The distributions pyproject.toml asks for, its optional ones included."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    requirements = list(project["dependencies"])
    for extra in project.get("optional-dependencies", {}).values():
        requirements += extra
    return {_normalised(re.match(r"[A-Za-z0-9_.\-]+", requirement).group()) for requirement in requirements}


def test_every_imported_package_is_declared_in_pyproject():
    owners_of = module_owners()
    declared = declared_distributions()
    third_party = {
        module: files
        for module, files in imported_modules().items()
        if module != "fcbt" and module not in sys.stdlib_module_names and module != "__future__"
    }
    assert {"numpy", "torch", "lerobot", "tqdm", "PIL", "h5py"} <= set(third_party)  # the walk finds imports
    undeclared = {}
    for module, files in sorted(third_party.items()):
        owners = {_normalised(owner) for owner in owners_of.get(module, [module])}
        if not owners & (declared | NOT_DECLARED_ON_PURPOSE):
            undeclared[module] = (sorted(owners), sorted(files)[:3])
    assert not undeclared, f"imported but not declared in pyproject.toml: {undeclared}"
