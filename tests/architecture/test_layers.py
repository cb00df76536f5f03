"""The arrows run one way: physics.numerics -> physics.effects -> physics models -> surrogates
-> uq -> studies, and no import cycle between modules (docs/architecture.md).

Inside a layer the order is fixed too: the support before the rig that carries it, the core
of ``uq`` before ``uq.diagnosis``, the studies before the command line that runs them. The
imports are read with ``ast``, function-local ones included, so a lazy import that runs back
up is caught as well.
"""
import pytest

from tests.architecture.imports import internal_edges, modules

# group prefix -> rank; a module may import its own group or a group of lower or equal rank
RANKS = (
    ("physics.numerics", (0, 0)),
    ("physics.effects", (1, 0)),
    ("physics.support", (2, 0)),
    ("physics.drivetrain", (2, 0)),
    ("physics.rig", (2, 1)),
    ("physics", (2, 2)),
    ("surrogates", (3, 0)),
    ("uq.diagnosis", (4, 1)),
    ("uq", (4, 0)),
    ("studies.cli", (5, 1)),
    ("studies", (5, 0)),
)


def group(module: str) -> str:
    for prefix, _ in RANKS:
        if module == prefix or module.startswith(prefix + "."):
            return prefix
    raise AssertionError(f"module {module} belongs to no layer")


def rank(module: str) -> tuple[int, int]:
    return dict(RANKS)[group(module)]


def test_every_module_has_a_layer():
    assert {group(name) for name in modules()} == {p for p, _ in RANKS}


def test_no_arrow_runs_back_up():
    back = [f"{a}:{line} imports {b}" for a, b, line in internal_edges()
            if group(a) != group(b) and rank(b) > rank(a)]
    assert not back, "imports against the layer order:\n" + "\n".join(back)


@pytest.mark.parametrize("lower, upper", [("physics.support", "physics.rig"), ("uq", "uq.diagnosis"),
                                          ("studies", "studies.cli"), ("physics.numerics", "physics.effects"),
                                          ("physics.support", "physics.drivetrain")])
def test_named_arrows(lower, upper):
    wrong = [f"{a}:{line} imports {b}" for a, b, line in internal_edges() if group(a) == lower and group(b) == upper]
    assert not wrong, f"{lower} must not import {upper}: {wrong}"


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the directed graph as a list of nodes, or None (iterative depth-first search)."""
    state = dict.fromkeys(graph, 0)  # 0 new, 1 on the current path, 2 done
    for root in graph:
        if state[root]:
            continue
        path, stack = [root], [iter(sorted(graph[root]))]
        state[root] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif state.get(nxt) == 0:
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(graph[nxt])))
    return None


def test_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle():
    graph = {name: set() for name in modules()}
    for a, b, _ in internal_edges():
        # a package's __init__ re-exporting its own modules is no cycle with them
        if b in graph and b != a and not b.startswith(a + "."):
            graph[a].add(b)
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
