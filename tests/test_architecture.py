"""The layering the README describes: Optuna behind the study package, no import cycles."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("envs", "sweeper")
# Optuna's storage, studies and trials only in sweeper/study/; its samplers in the sampled
# search policy (random/TPE is an Optuna sampler); its dashboard in the `dashboard` command
MAY_IMPORT_OPTUNA = ("sweeper/study/", "sweeper/search/sampled.py", "sweeper/cli/read.py")


def modules() -> dict[str, Path]:
    """Every module of the packages by dotted name (a package by its own name)."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def imports(path: Path) -> list[tuple[str, list[str]]]:
    """(module, names) of every import in the module, those inside functions too (a deferred
    import is still a dependency), relative ones resolved, but not those under
    `if TYPE_CHECKING:` (annotations only)."""
    tree = ast.parse(path.read_text())
    typing_only = {
        id(inner)
        for node in ast.walk(tree)
        if isinstance(node, ast.If)
        and ast.unparse(node.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING")
        for inner in ast.walk(node)
    }
    package = path.relative_to(ROOT).parent.parts
    found = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            found += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else ()
            module = ".".join([*base, *([node.module] if node.module else [])])
            found.append((module, [a.name for a in node.names]))
    return found


def test_only_the_study_package_and_the_sampler_policy_import_optuna():
    offenders = []
    for path in modules().values():
        rel = path.relative_to(ROOT).as_posix()
        for module, _ in imports(path):
            if module.split(".")[0] in ("optuna", "optuna_dashboard"):
                if not rel.startswith(MAY_IMPORT_OPTUNA):
                    offenders.append(f"{rel}: {module}")
    assert not offenders, f"Optuna imported outside sweeper/study/: {offenders}"


def test_the_packages_import_each_other_without_cycles():
    known = modules()
    graph: dict[str, set[str]] = {}
    for name, path in known.items():
        edges = set()
        for module, names in imports(path):
            submodules = {f"{module}.{n}" for n in names} & known.keys()
            # `from pkg import submodule` imports the submodule, else the module itself
            edges |= (submodules or ({module} & known.keys())) - {name}
        graph[name] = edges

    cycles = []
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(path[path.index(nxt) :] + [nxt])
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not cycles, " ; ".join(" -> ".join(c) for c in cycles)
