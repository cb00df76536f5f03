"""Inside ``uq.diagnosis`` the arrows run one way: each subpackage imports only those before it in
:data:`ORDER`, and none imports the modules at the top (targets, selection, arguments, synthetic)."""
from tests.architecture.imports import internal_edges

ORDER = ("measurements", "calibration", "discrepancy", "screening", "report", "ladder")
TOP = len(ORDER)  # the modules directly in uq.diagnosis


def level(module: str) -> int | None:
    """The place of ``module`` in ORDER, TOP for a module at the top of uq.diagnosis, None outside it."""
    parts = module.split(".")
    if parts[:2] != ["uq", "diagnosis"] or len(parts) < 3:
        return None
    return ORDER.index(parts[2]) if parts[2] in ORDER else TOP


def test_the_subpackages_import_only_those_before_them():
    back = [f"{a}:{line} imports {b}" for a, b, line in internal_edges()
            if level(a) is not None and level(b) is not None and level(b) > level(a)]
    assert not back, "imports against the order of uq.diagnosis:\n" + "\n".join(back)


def test_the_order_names_every_subpackage():
    from tests.architecture.imports import modules

    subpackages = {m.split(".")[2] for m in modules() if m.startswith("uq.diagnosis.") and m.count(".") >= 3}
    assert subpackages == set(ORDER)


KINDS = ("uq.diagnosis.ladder.support", "uq.diagnosis.ladder.drivetrain")  # one module per model kind
GENERIC = ("uq.diagnosis.ladder.ladder", "uq.diagnosis.ladder.refit", "uq.diagnosis.ladder.verdict",
           "uq.diagnosis.ladder.protocol")


def test_the_ladder_knows_no_model_kind_and_no_kind_knows_another():
    """The one ladder runs over its protocol: it imports no kind's module, and a kind imports neither another
    kind nor the ladder's loop (so a new kind is one new module beside them)."""
    edges = [(a, b) for a, b, _ in internal_edges()]
    assert not [(a, b) for a, b in edges if a in GENERIC and b in KINDS]
    assert not [(a, b) for a, b in edges if a in KINDS and (b in KINDS or b in GENERIC[:3])]
    assert {b for a, b in edges if a in KINDS} >= {"uq.diagnosis.ladder.protocol"}  # both speak the protocol
