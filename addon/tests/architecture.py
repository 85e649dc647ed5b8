"""The rules that keep the add-on's structure, checked from the source alone (no
imports are executed): ``problems(root)`` lists every violation in the package below
``root``.

- No import cycles between modules (imports inside functions count: a lazy import is
  a dependency all the same). The root package ``vitrify/__init__`` is the add-on's
  entry point, not a module others depend on: it imports ``blender`` only when
  Blender registers the add-on, and every module may read its ``__version__``.
- ``bpy`` and Blender's other modules only inside ``blender/``.
- Data flow one way: a subpackage imports only the layers before it (``LAYERS``).
- No module imports another module's private (``_``) name or a private module; the
  compiled core ``_native`` is imported by its loader ``native`` alone. Only
  ``__version__`` is read from the root package (nothing is re-exported through it).
- Every module belongs to a layer, and no import is hidden in ``importlib`` or
  ``__import__`` calls.
"""

from __future__ import annotations

import ast
import os

BLENDER_MODULES = {"bpy", "bpy_extras", "bpy_types", "mathutils", "bmesh", "gpu", "gpu_extras", "bgl", "blf",
                   "bl_math", "bl_ui", "bl_operators", "bl_keymap_utils", "addon_utils", "idprop", "aud", "freestyle",
                   "rna_prop_ui", "imbuf", "cycles"}

# What each part of the package may import (besides itself and the root package).
# The pipeline's order: spec -> (grains, packing, ... in native) -> outputs (io) ->
# analyses -> the command line and Blender, which sit side by side at the end.
LAYERS = {
    "errors": set(),
    "faults": set(),
    "processes": set(),
    "native": set(),
    "files": {"errors"},
    "spec": {"errors", "files"},
    "io": {"errors", "faults", "files", "native"},
    "ct": {"errors", "files", "native", "io"},
    "pipeline": {"errors", "faults", "files", "native", "spec", "io", "ct"},
    "analysis": {"errors", "files", "native", "spec", "io", "ct", "pipeline"},
    "cli": {"errors", "faults", "files", "processes", "native", "spec", "io", "ct", "pipeline", "analysis"},
    "blender": {"errors", "faults", "files", "processes", "native", "spec", "io", "ct", "pipeline", "analysis"},
    "__main__": {"cli"},
}


def modules(root: str, package: str) -> dict[str, str]:
    """Module name -> file, for every .py file of ``root/package``."""
    out = {}
    base = os.path.join(root, package)
    for folder, dirs, files in os.walk(base):
        dirs[:] = sorted(d for d in dirs if not d.startswith((".", "__pycache__")))
        for f in sorted(files):
            if f.endswith(".py"):
                rel = os.path.relpath(os.path.join(folder, f), root)[:-3].replace(os.sep, ".")
                out[rel[: -len(".__init__")] if rel.endswith(".__init__") else rel] = os.path.join(folder, f)
    return out


def imports(name: str, path: str, tree: ast.AST, known: set[str]) -> list[tuple[str, str, int]]:
    """(imported module, imported name or '', line) for every import in the file,
    resolved to the package's modules where they are one."""
    is_pkg = path.endswith("__init__.py")
    pkg = name if is_pkg else name.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, "", node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = pkg.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.append((sub, "", node.lineno) if sub in known else (mod, a.name, node.lineno))
    return out


def dynamic_imports(tree: ast.AST) -> list[int]:
    """Lines that call importlib.import_module or __import__."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            if (isinstance(f, ast.Name) and f.id in ("__import__", "import_module")) or \
                    (isinstance(f, ast.Attribute) and f.attr == "import_module"):
                out.append(node.lineno)
    return out


def part(name: str, package: str) -> str:
    rest = name[len(package) + 1:]
    return rest.split(".")[0] if rest else ""


def problems(root: str, package: str = "vitrify") -> list[str]:
    mods = modules(root, package)
    known = set(mods)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    found = []
    for m, path in mods.items():
        where = os.path.relpath(path, root)
        mine = part(m, package)
        if mine not in LAYERS and m != package:
            found.append(f"{where}: {mine} belongs to no layer (add it to LAYERS)")
        with open(path, encoding="utf-8") as fh:
            tree = ast.parse(fh.read(), path)
        for line in dynamic_imports(tree):
            found.append(f"{where}:{line}: imports dynamically (importlib / __import__): import statically")
        for target, name, line in imports(m, path, tree, known):
            top = target.split(".")[0]
            if top in BLENDER_MODULES and mine != "blender":
                found.append(f"{where}:{line}: imports {top} outside blender/")
            if target == f"{package}._native" or (target == package and name == "_native"):
                if m != f"{package}.native":
                    found.append(f"{where}:{line}: imports the compiled core directly (use {package}.native.load)")
                continue
            if target not in known and target != package:
                continue
            if name.startswith("_") and not name.startswith("__"):
                found.append(f"{where}:{line}: imports the private name {name} of {target}")
            if target.rpartition(".")[2].startswith("_") and not target.rpartition(".")[2].startswith("__"):
                found.append(f"{where}:{line}: imports the private module {target}")
            if target == package and name and name != "__version__":
                found.append(f"{where}:{line}: imports {name} from the root package (only __version__ is read "
                             f"from it)")
            if target == package or m == package:
                continue  # the root package: the add-on's entry point (see the module docstring)
            theirs = part(target, package)
            if theirs != mine and mine in LAYERS and theirs not in LAYERS[mine]:
                allowed = ", ".join(sorted(LAYERS[mine])) or "nothing else"
                found.append(f"{where}:{line}: {mine} imports {theirs}; it may import only {allowed}")
            if target != m:
                graph[m].add(target)
    found += [f"import cycle: {' -> '.join(c)}" for c in cycles(graph)]
    return found


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(_cycle_in(sorted(comp), graph))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _cycle_in(comp: list[str], graph: dict[str, set[str]]) -> list[str]:
    """A concrete cycle through the component's first module (breadth-first)."""
    members, start = set(comp), comp[0]
    prev, queue = {start: None}, [start]
    while queue:
        v = queue.pop(0)
        for w in sorted(graph[v] & members):
            if w == start:
                path = [v]
                while prev[path[-1]] is not None:
                    path.append(prev[path[-1]])
                return list(reversed(path)) + [start]
            if w not in prev:
                prev[w] = v
                queue.append(w)
    return comp
