"""The project's structure: its modules import each other without a cycle (module-level and
deferred imports alike), the library never imports the commands, and every module says its job
in a docstring."""

import ast
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
#: the source folders and the package names they are installed as (pyproject.toml)
PACKAGES = {"tishock": ROOT / "tishock", "tishock.kernels": ROOT / "kernels", "tishock.scenarios": ROOT / "scenarios"}


def modules() -> dict[str, Path]:
    """Every module of the project: dotted name -> file."""
    found = {}
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join([package, *parts])] = path
    return found


def imports_of(name: str, path: Path, known) -> set[str]:
    """The project modules that module ``name`` imports anywhere in its text."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{a.name}" for a in node.names] + [base]
        else:
            continue
        for t in targets:
            while t and t not in known:  # "from tishock.io import x" -> tishock.io
                t = t.rsplit(".", 1)[0] if "." in t else ""
            if t and t != name:
                out.add(t)
    return out


def graph() -> dict[str, set[str]]:
    found = modules()
    return {name: imports_of(name, path, found) for name, path in found.items()}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g[v]:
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
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def test_the_checker_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    g = graph()
    assert len(g) > 30 and "tishock.kernels.sph" in g["tishock.simulation"]  # the graph is really read
    assert cycles(g) == []


def test_the_library_never_imports_the_commands():
    g = graph()
    # tishock.__main__ is `python -m tishock`: the command line's entry, not library
    library = [m for m in g if not m.startswith("tishock.commands") and m != "tishock.__main__"]
    offenders = {m: sorted(t for t in g[m] if t.startswith("tishock.commands")) for m in library}
    assert {m: t for m, t in offenders.items() if t} == {}


def test_every_module_says_its_job():
    silent = [name for name, path in sorted(modules().items())
              if len((ast.get_docstring(ast.parse(path.read_text())) or "").split()) < 5]
    assert len(modules()) > 30 and silent == [], f"modules with no docstring saying what they are for: {silent}"


def test_one_registry_of_eos_kinds():
    """The host classes (tishock.eos.EOS_TYPES) and the kernels' formulas go by the same kinds,
    and each class evaluates the formula of its kind."""
    from tishock.eos import EOS_TYPES
    from tishock.kernels.eos import FORMULAS
    from tishock.kernels.sph import EOS_FORMULAS
    from tishock.materials import DIAMOND_EOS

    assert set(EOS_TYPES) == set(FORMULAS) == set(EOS_FORMULAS)
    for kind, cls in EOS_TYPES.items():
        assert cls.kind == kind and cls.formula is FORMULAS[kind]
    assert set(DIAMOND_EOS) <= set(EOS_TYPES)
