"""One definition each, and no string deciding, in the diagnosis (read from the source with ``ast``).

- the selection loop (a step ranked by ``rank_step``) is written once, in :mod:`uq.diagnosis.ladder.ladder`;
- no code compares with a verdict's or a gate's words, outside :mod:`uq.diagnosis.report.words`;
- effect parameters are told by the parameter vector's flag, never by ``"." in name``;
- chi2/nu's nu (``max(n - p, 1)``) and delta BIC's penalty (``k * log(n)``) are written only in
  :mod:`uq.diagnosis.calibration.evidence`;
- no ``except ValueError`` turns an error into NaN (a point outside the model raises
  :class:`physics.numerics.checks.OutsideValidity`, which is no ValueError).
Each test also runs its finder on a snippet that breaks the rule, so it cannot pass by finding nothing.
"""
from __future__ import annotations

import ast
from pathlib import Path

from physics.numerics.checks import OutsideValidity
from tests.architecture.imports import module_name, source_files
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.screening.gates import Gate

EVIDENCE = "uq.diagnosis.calibration.evidence"
WORDS = "uq.diagnosis.report.words"
LADDER = "uq.diagnosis.ladder.ladder"
DECIDING = {v.value for v in Verdict} | {g.value.split("{", 1)[0].strip() for g in Gate}


def trees() -> dict[str, ast.AST]:
    return {module_name(p): ast.parse(p.read_text(encoding="utf-8"), filename=str(p)) for p in source_files()}


def parsed(code: str) -> ast.AST:
    return ast.parse(code)


def _name(node: ast.AST) -> str:
    return node.attr if isinstance(node, ast.Attribute) else getattr(node, "id", "")


def selection_loops(tree: ast.AST) -> int:
    """Calls of rank_step: each is a selection loop's step."""
    return sum(isinstance(n, ast.Call) and _name(n.func) == "rank_step" for n in ast.walk(tree))


def word_comparisons(tree: ast.AST) -> list[int]:
    """Lines comparing (==, !=, in, not in) with a verdict's or a gate's words, or a tuple/set of them."""
    def words(node: ast.AST) -> bool:
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return node.value in DECIDING
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            return any(words(e) for e in node.elts)
        return False
    return [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Compare)
            and any(isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn)) for op in n.ops)
            and any(words(x) for x in [n.left, *n.comparators])]


def dot_in_name(tree: ast.AST) -> list[int]:
    """Lines with ``"." in <something>``."""
    return [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Compare) and isinstance(n.left, ast.Constant)
            and n.left.value == "." and any(isinstance(op, (ast.In, ast.NotIn)) for op in n.ops)]


def nu_formulas(tree: ast.AST) -> list[int]:
    """Lines with ``max(a - b, 1)``: the degrees of freedom of chi2/nu."""
    return [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Call) and _name(n.func) == "max"
            and len(n.args) == 2 and isinstance(n.args[0], ast.BinOp) and isinstance(n.args[0].op, ast.Sub)
            and isinstance(n.args[1], ast.Constant) and n.args[1].value == 1]


def bic_penalties(tree: ast.AST) -> list[int]:
    """Lines multiplying by a logarithm (``k * np.log(n)``, ``k * log_n``): delta BIC's penalty."""
    def log(node: ast.AST) -> bool:
        return (isinstance(node, ast.Call) and _name(node.func) == "log") or _name(node) == "log_n"
    return [n.lineno for n in ast.walk(tree) if isinstance(n, ast.BinOp) and isinstance(n.op, ast.Mult)
            and (log(n.left) or log(n.right))]


def nan_from_value_error(tree: ast.AST) -> list[int]:
    """Lines of ``except ValueError`` (alone or in a tuple) whose handler makes NaN (directly, or by swallowing the
    error inside a handler that does)."""
    def catches(handler: ast.ExceptHandler) -> bool:
        types = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
        return any(_name(t) == "ValueError" for t in types if t is not None)

    def makes_nan(handler: ast.ExceptHandler) -> bool:
        body = ast.Module(body=handler.body, type_ignores=[])
        return any((isinstance(n, ast.Attribute) and n.attr == "nan") or
                   (isinstance(n, ast.Constant) and str(n.value).lower() == "nan") for n in ast.walk(body))
    return [h.lineno for h in ast.walk(tree) if isinstance(h, ast.ExceptHandler) and catches(h) and makes_nan(h)]


def found(finder, skip: tuple[str, ...] = (), within: str = "") -> dict[str, list]:
    return {m: hits for m, tree in trees().items()
            if m.startswith(within) and m not in skip and (hits := finder(tree))}


def test_the_selection_loop_is_written_once():
    loops = {m: n for m, tree in trees().items() if (n := selection_loops(tree))}
    assert loops == {LADDER: 1}, loops
    assert selection_loops(parsed("for _ in range(3):\n    cands = rank_step(pool, [], f)"))


def test_no_code_compares_with_verdict_or_gate_words():
    assert not found(word_comparisons, skip=(WORDS,))
    assert word_comparisons(parsed('v == "mismatch"\nr in (None, "the cross-validated error does not fall")')) == [1, 2]
    assert not word_comparisons(parsed("v is Verdict.MISMATCH"))


def test_effect_parameters_are_not_told_by_a_dot_in_their_name():
    assert not found(dot_in_name)
    assert dot_in_name(parsed('[n for n in names if "." in n]')) == [1]


def test_chi2_per_dof_and_delta_bic_are_written_once():
    assert not found(nu_formulas, skip=(EVIDENCE,), within="uq.diagnosis")
    assert not found(bic_penalties, skip=(EVIDENCE,), within="uq.diagnosis")
    assert found(nu_formulas, within=EVIDENCE) and found(bic_penalties, within=EVIDENCE)
    assert nu_formulas(parsed("c = cal.chi2 / max(n - len(theta), 1)")) == [1]
    assert bic_penalties(parsed("d = gain / s - k * np.log(n)\ne = base - k * log_n")) == [1, 2]


def test_no_value_error_is_turned_into_nan():
    assert not found(nan_from_value_error)
    bad = ("try:\n    f()\nexcept (ValueError, KeyError):\n    out = np.nan\n"
           "try:\n    g()\nexcept ValueError:\n    x = float('nan')")
    assert nan_from_value_error(parsed(bad)) == [3, 7]
    assert not nan_from_value_error(parsed("try:\n    f()\nexcept ValueError:\n    raise InputError('x')"))
    assert not issubclass(OutsideValidity, ValueError)


def test_the_finders_read_real_files():
    assert Path(__file__).exists() and len(trees()) > 100  # the whole source, not an empty selection
