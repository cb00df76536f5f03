"""The hostile cases of ``benchmarks/hostile_campaign.py``: paths, chunk folders and locks, user effects,
API arguments, drivetrain measurements, and cases that must still succeed."""
from __future__ import annotations

import contextlib
import io
import json
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from studies.cli.main import main
from tests.studies.cli.reliability_data import raw_test, tiny_dataset

MEASURED = "temperature_C,force_N,frequency_Hz,stiffness_N_per_m,damping_Ns_per_m\n" + "\n".join(
    ["30,1200,40,2e7,9000", "80,1200,40,1.5e7,7000", "30,2400,80,2.1e7,8000", "80,2400,80,1.6e7,6500"]) + "\n"
MARKER = ".twinrig-output.json"


@dataclass
class Case:
    name: str
    setup: Callable[[Path], list | Callable]  # -> argv for main(), or a callable for an API case
    expect: str = "refuse"  # or "succeed"
    must: tuple = ()  # words the refusal must name
    may_change: tuple = ()  # paths (relative) the case may create or change
    seconds: int = 60
    notes: list = field(default_factory=list)


# -- the cases ---------------------------------------------------------------------------------------------
WRITERS = {  # name -> (argv with {o}, output kind)
    "predict": (["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40", "-o", "{o}"],
                "file"),
    "diagnose-json": (["diagnose", "m.csv", "--json", "{o}", "--no-progress"], "file"),
    "diagnose-folder": (["diagnose", "m.csv", "-o", "{o}", "--no-progress"], "folder"),
    "modal": (["modal", "drivetrain", "--torque", "20", "-o", "{o}"], "file"),
    "identify": (["identify", "raw", "-o", "{o}"], "file"),
    "simulate": (["rig", "simulate", "c.csv", "-o", "{o}", "--duration", "0.05", "--settle", "0.01", "--quiet"],
                 "folder"),
    "generate": (["dataset", "generate", "--n", "8", "--no-progress", "-o", "{o}"], "file"),
    "train": (["surrogate", "train", "ds.parquet", "-o", "{o}"], "folder"),
    "surrogate-predict": (["surrogate", "predict", "gp", "p.csv", "-o", "{o}"], "file"),
    "report": (["report", "run", "-o", "{o}"], "file"),
}


def _fill(argv, **paths):
    return [str(a).format(**paths) for a in argv]


def _forged(folder: Path, files) -> None:
    folder.mkdir(exist_ok=True)
    (folder / "mine.csv").write_text("a user's data")
    (folder / MARKER).write_text(json.dumps({"written_by": "twinrig", "state": "finished", "files": files}))


def path_cases() -> list[Case]:
    cases = []
    for name, (argv, kind) in WRITERS.items():
        def case(label, make, must=(), overwrite=True, argv=argv, name=name):
            def setup(work, make=make):
                return _fill(argv, o=make(work)) + (["--overwrite"] if overwrite else [])
            cases.append(Case(f"{name}: {label}", setup, must=must))

        def link_file(w):
            (w / "L").symlink_to(w / "thesis.docx")
            return w / "L"

        def link_dir(w):
            (w / "L").symlink_to(w / "results", target_is_directory=True)
            return w / "L"

        case("output is a link to a user's file", link_file, ("symbolic link",))
        case("output is a link to a user's folder", link_dir, ("symbolic link",))
        case("output goes through ghost/..", lambda w: w / "ghost" / ".." / "x.out", ("ghost",))
        case("output name of 251 bytes", lambda w: w / ("y" * 251), ("too long",))
        case("output under a user's file", lambda w: w / "thesis.docx" / "x", ("thesis.docx",))
        if kind == "file":
            case("a user's file, no --overwrite", lambda w: w / "thesis.docx", ("--overwrite",), overwrite=False)
            case("output is a user's folder", lambda w: w / "results", ("folder",))
        else:
            case("a user's folder with --overwrite", lambda w: w / "results", ("summary.md",))
            case("forged marker, hashes wrong", lambda w: (_forged(w / "F", {"mine.csv": "0" * 64}), w / "F")[1],
                 ("mine.csv",))
            case("forged marker, files: []", lambda w: (_forged(w / "F", []), w / "F")[1], ("mine.csv",))
            case("forged marker, files: {}", lambda w: (_forged(w / "F", {}), w / "F")[1], ("mine.csv",))
    # outputs that are inputs
    same = [
        ("diagnose --json onto its measurements", ["diagnose", "m.csv", "--json", "m.csv"], ("also an input",)),
        ("diagnose -o the folder holding its input", ["diagnose", "m.csv", "-o", "."], ("input",)),
        ("predict onto its points", ["predict", "support", "pts.csv", "-o", "pts.csv"], ("also an input",)),
        ("identify onto one of its raw tests", ["identify", "raw", "-o", "raw/t.csv"], ("one of the raw tests",)),
        ("surrogate predict onto its points", ["surrogate", "predict", "gp", "p.csv", "-o", "p.csv"], ("input",)),
        ("train into the folder holding its dataset", ["surrogate", "train", "ds.parquet", "-o", "."],
         ("holds the input",)),
        ("train onto its dataset", ["surrogate", "train", "ds.parquet", "-o", "ds.parquet"], ("ds.parquet",)),
        ("validate plot onto the dataset", ["surrogate", "validate", "gp", "ds.parquet", "--plot", "ds.parquet"],
         ("input",)),
        ("simulate onto its conditions", ["rig", "simulate", "c.csv", "-o", "c.csv"], ("c.csv",)),
        ("report onto its run folder", ["report", "run", "-o", "run"], ("run",)),
        ("diagnose --json and -o the same", ["diagnose", "m.csv", "--json", "same", "-o", "same"], ("same place",)),
    ]
    for label, argv, must in same:
        cases.append(Case(f"same place: {label}", lambda w, argv=argv: argv + ["--overwrite"], must=must))

    def alias(w):
        (w / "alias.json").symlink_to(w / "m.csv")
        return ["diagnose", "m.csv", "--json", "alias.json", "--overwrite"]

    cases.append(Case("same place: --json a link to the measurements", alias, must=("also an input",)))
    return cases


def chunk_cases() -> list[Case]:
    def users_folder(w):
        (w / "d.parquet.chunks").mkdir()
        (w / "d.parquet.chunks" / "keep.csv").write_text("mine")
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    def link(w):
        (w / "d.parquet.chunks").symlink_to(w / "results", target_is_directory=True)
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    def a_file(w):
        (w / "d.parquet.chunks").write_text("mine")
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    def empty(w):
        (w / "d.parquet.chunks").mkdir()
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    def forged(w):
        _forged(w / "d.parquet.chunks", {"mine.csv": "0" * 64})
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    def live_lock_unrelated(w):
        (w / ".d.parquet.lock").write_text(str(os.getppid()))
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    def lock_reused_id(w):
        (w / ".d.parquet.lock").write_text(json.dumps({"pid": os.getppid(), "host": os.uname().nodename,
                                                       "start": "1", "command": "old"}))
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    def garbage_lock(w):
        (w / ".d.parquet.lock").write_bytes(b"\xff\x00garbage")
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    def other_host_lock(w):
        (w / ".d.parquet.lock").write_text(json.dumps({"pid": 1, "host": "another-machine", "command": "twinrig x"}))
        return ["dataset", "generate", "--n", "8", "--no-progress", "-o", "d.parquet"]

    made = ("d.parquet", ".d.parquet.lock")
    return [
        Case("chunks: a user's folder there", users_folder, must=("d.parquet.chunks",)),
        Case("chunks: a link to a user's folder", link, must=("symbolic link",)),
        Case("chunks: a user's file there", a_file, must=("d.parquet.chunks",)),
        Case("chunks: a user's empty folder", empty, must=("d.parquet.chunks",)),
        Case("chunks: a forged marker", forged, must=("d.parquet.chunks",)),
        Case("lock: only the id of a live unrelated process", live_lock_unrelated, "succeed", may_change=made),
        Case("lock: a live id whose start time differs", lock_reused_id, "succeed", may_change=made),
        Case("lock: garbage bytes", garbage_lock, "succeed", may_change=made),
        Case("lock: another host's run", other_host_lock, must=("another-machine",)),
        Case("sampling: an LHS of 300000 points starts at once", lambda w: _lhs_case(), "succeed", seconds=60),
    ]


def _lhs_case():
    def call():
        from physics.numerics.sampling import unit_sample

        unit_sample(300_000, 6, "lhs", seed=0)
    return call


EFFECT_HEAD = '''from dataclasses import dataclass
import time
import numpy as np
from physics.effects import BaseEffect, Parameter


@dataclass(frozen=True)
class Mine(BaseEffect):
    name: str = "mine"
    parameters: tuple = (Parameter("a", neutral=0.0, bounds=(0.0, 1.0), prior_sd=0.5),)

'''
HOOK_BODIES = {
    "bearing returns NaN": ("bearing_stiffness", "(self, p, K_b, T_s):\n        return K_b * np.nan", "non-finite"),
    "bearing returns inf": ("bearing_stiffness", "(self, p, K_b, T_s):\n        return K_b + np.inf", "non-finite"),
    "bearing wrong shape": ("bearing_stiffness", "(self, p, K_b, T_s):\n        return np.ones(7)", "shape"),
    "bearing complex": ("bearing_stiffness", "(self, p, K_b, T_s):\n        return K_b + 1j", "complex"),
    "bearing negative": ("bearing_stiffness", "(self, p, K_b, T_s):\n        return -K_b", "positive"),
    "bearing text": ("bearing_stiffness", "(self, p, K_b, T_s):\n        return 'stiff'", "not numbers"),
    "bearing None": ("bearing_stiffness", "(self, p, K_b, T_s):\n        return None", "not numbers"),
    "bearing raises": ("bearing_stiffness", "(self, p, K_b, T_s):\n        raise RuntimeError('my bug')", "line 13"),
    "bearing KeyError": ("bearing_stiffness", "(self, p, K_b, T_s):\n        return K_b * p['b']", "KeyError"),
    "clearance zero": ("clearance", "(self, p, c, T_f):\n        return 0 * c", "positive"),
    "clearance NaN": ("clearance", "(self, p, c, T_f):\n        return c + np.nan", "non-finite"),
    "cage negative": ("cage_stiffness", "(self, p, K, T_s):\n        return -K", "positive"),
    "film one value": ("film", "(self, p, K, C, film):\n        return K", "film"),
    "film NaN damping": ("film", "(self, p, K, C, film):\n        return K, C * np.nan", "non-finite"),
    "parallel wrong shape": ("parallel", "(self, p, T_s, omega):\n        return np.ones(5), 0.0", "shape"),
    "added mass NaN": ("added_mass", "(self, p, film):\n        return np.nan * film.eps", "non-finite"),
    "slow bearing (6 s a call)": ("bearing_stiffness", "(self, p, K_b, T_s):\n        time.sleep(6)\n"
                                  "        return K_b", "took"),
}
FILES = {
    "syntax error": ("def broken(:\n", ("e.py", "line 1", "SyntaxError")),
    "ImportError at import": ("import a_package_nobody_has\n", ("e.py", "line 1", "a_package_nobody_has")),
    "exception at import": ("x = 1\nraise RuntimeError('boom')\n", ("e.py", "line 2", "boom")),
    "equal bounds": (EFFECT_HEAD.replace("(0.0, 1.0)", "(0.5, 0.5)").replace("neutral=0.0", "neutral=0.5"),
                     ("e.py", "low < high")),
    "zero prior width": (EFFECT_HEAD.replace("prior_sd=0.5", "prior_sd=0.0"), ("e.py", "prior_sd")),
    "neutral outside its bounds": (EFFECT_HEAD.replace("neutral=0.0", "neutral=5.0"), ("e.py", "neutral")),
    "EFFECTS holds a number": ("EFFECTS = (3,)\n", ("e.py", "not an effect")),
    "no effect in it": ("x = 1\n", ("e.py", "no effect")),
    "__init__ raises": (EFFECT_HEAD + "    def __post_init__(self):\n        raise ValueError('nope')\n",
                        ("e.py", "nope")),
    "sys.exit at import": ("import sys\nsys.exit(3)\n", ("e.py", "SystemExit")),
    "not UTF-8": (b"\xff\xfe\x00bad", ("e.py",)),
}


def effect_cases() -> list[Case]:
    cases = []
    for label, (hook, body, word) in HOOK_BODIES.items():
        text = EFFECT_HEAD + f"    def {hook}{body}\n"

        def setup(w, text=text):
            (w / "e.py").write_text(text)
            return ["diagnose", "m.csv", "--effects", "e.py", "--only", "mine", "--json", "d.json", "--no-progress"]
        cases.append(Case(f"user hook: {label}", setup, must=("mine", word), seconds=120))
    for label, (text, must) in FILES.items():
        def setup(w, text=text):
            (w / "e.py").write_bytes(text if isinstance(text, bytes) else text.encode())
            return ["diagnose", "m.csv", "--effects", "e.py", "--no-progress"]
        cases.append(Case(f"effects file: {label}", setup, must=must))

        def hidden(w, text=text):
            (w / "e.py").write_bytes(text if isinstance(text, bytes) else text.encode())
            return ["study", "hidden-effect", "-o", "out", "--effects", "e.py"]
        cases.append(Case(f"hidden-effect --effects: {label}", hidden, must=must))

    def folder(w):
        (w / "fx").mkdir()
        return ["diagnose", "m.csv", "--effects", "fx"]
    cases.append(Case("effects: a folder", folder, must=("is a folder",)))
    cases.append(Case("effects: a missing file", lambda w: ["diagnose", "m.csv", "--effects", "nope.py"],
                      must=("no such file",)))
    cases.append(Case("effects: an unknown module", lambda w: ["diagnose", "m.csv", "--effects", "no.such.module"],
                      must=("no.such.module",)))
    return cases


def api_cases() -> list[Case]:
    import numpy as np
    import pandas as pd

    meas = pd.read_csv(io.StringIO(MEASURED))

    def diag(**kw):
        def call():
            from uq.diagnosis import diagnose
            diagnose(kw.pop("measurements", meas), **kw)
        return call

    def call(f):
        return lambda w: f

    cases = [Case(f"diagnose({k}={v!r})", call(diag(**{k: v})), must=(k,)) for k, v in [
        ("candidates", []), ("candidates", "end_seals"), ("candidates", 7), ("max_effects", -1), ("max_effects", 0),
        ("max_effects", True), ("n_boot", 0), ("n_boot", -3), ("seed", -1), ("seed", "x"), ("discrepancy", "no")]]
    cases += [Case(f"diagnose(measurements={v!r})", call(diag(measurements=v)), must=("measurements",))
              for v in (None, 3, [1, 2])]
    cases.append(Case("diagnose(model='nope')", call(diag(model="nope")), must=("nope",)))
    cases.append(Case("diagnose(candidates=['no_such_effect'])", call(diag(candidates=["no_such_effect"])),
                      must=("no_such_effect",)))

    def evaluate(points):
        def f():
            from physics.support.model import SupportModel
            SupportModel.reference().evaluate(points)
        return f

    series = pd.Series({"force_N": 1200.0, "frequency_Hz": 40.0, "temperature_C": 30.0})

    def series_by_label():
        from physics.support.model import SupportModel
        m = SupportModel.reference()
        a = m.evaluate(series)["stiffness_N_per_m"].iloc[0]
        b = m.evaluate(pd.DataFrame([series]))["stiffness_N_per_m"].iloc[0]
        if a != b:
            print("twinrig: error: the Series was read by position", file=sys.stderr)
            sys.exit(0)  # silent wrong: judged as exit 0 of a case that must refuse
    cases.append(Case("evaluate(a labelled Series) reads by label", call(series_by_label), "succeed"))
    frame = {"temperature_C": [30.0], "force_N": [1200.0], "frequency_Hz": [40.0]}
    for label, points, word in [
        ("a boolean temperature", pd.DataFrame(frame | {"temperature_C": [True]}), "real numbers"),
        ("a complex force", pd.DataFrame(frame | {"force_N": [1200 + 1j]}), "real numbers"),
        ("a complex array", np.array([[30, 1200, 40 + 1j]]), "complex"),
        ("a text column", pd.DataFrame(frame | {"force_N": ["1200"]}), "real numbers"),
        ("no rows", pd.DataFrame(frame).iloc[:0], "empty"),
        ("a NaN force", pd.DataFrame(frame | {"force_N": [np.nan]}), "force"),
    ]:
        cases.append(Case(f"evaluate({label})", call(evaluate(points)), must=(word,)))

    def modal(t):
        def f():
            from physics.drivetrain import DrivetrainModel
            DrivetrainModel.reference().modal(torque_Nm=t)
        return f
    for t in ([], True, [True, 2.0], 1 + 2j, "20", [[1.0, 2.0]]):
        cases.append(Case(f"modal(torque_Nm={t!r})", call(modal(t)), must=("torque_Nm",)))

    def gp(n, y):
        def f():
            from surrogates import GPSurrogate
            X = pd.DataFrame({"x": np.linspace(0, 1, n)})
            GPSurrogate().fit(X, pd.DataFrame({"y": y(X["x"].to_numpy())}))
        return f
    cases.append(Case("GP on 2 rows", call(gp(2, np.exp)), must=("2 training rows",)))
    cases.append(Case("GP on a constant output", call(gp(20, lambda x: 0 * x + 1)), must=("constant",)))
    cases.append(Case("GP on an all-zero output", call(gp(20, lambda x: 0 * x)), must=("constant",)))
    return cases


def drivetrain_cases() -> list[Case]:
    def one_torque(w):
        (w / "modal.csv").write_text("torque_Nm,mode,frequency_Hz\n20,0,60\n20,1,600\n")
        return ["diagnose", "modal.csv", "--model", "drivetrain", "--no-progress"]

    def duplicated(w):
        (w / "modal.csv").write_text("torque_Nm,mode,repeat,frequency_Hz\n5,0,1,60\n5,0,1,61\n20,0,1,62\n")
        return ["diagnose", "modal.csv", "--model", "drivetrain", "--no-progress"]
    return [Case("drivetrain: all rows at one torque", one_torque, must=("one torque", "modal.csv")),
            Case("drivetrain: a (torque, mode, repeat) twice", duplicated, must=("same (torque_Nm, mode, repeat)",))]


def boundary_cases() -> list[Case]:
    """The error boundary: a bug is reported as a bug, and what the user can fix stays one line."""
    def bug(w):
        def action():
            from physics.support.model import SupportModel

            def broken(self, points):
                raise ValueError("boom")

            original, err = SupportModel.evaluate, io.StringIO()
            SupportModel.evaluate = broken
            try:
                with contextlib.redirect_stderr(err):
                    code = main(["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40"])
            finally:
                SupportModel.evaluate = original
            text = err.getvalue()
            if code != 70 or "ValueError: boom" not in text or "this is a bug in twinrig" not in text:
                raise RuntimeError(f"a bug not reported as one: exit {code}: {text[-300:]}")
        return action

    def older_surrogate(w):
        from surrogates.base import integrity_hash

        meta = json.loads((w / "gp" / "metadata.json").read_text())
        del meta["configuration"]
        meta["integrity"]["sha256"] = integrity_hash(meta, w / "gp", meta["integrity"]["files"])
        (w / "gp" / "metadata.json").write_text(json.dumps(meta))
        return ["surrogate", "predict", "gp", "p.csv", "-o", "pred.csv"]

    def broken_report(w):
        (w / "run" / "report.json").write_text('{"title": "a run", ')
        return ["report", "run", "-o", "index.html"]
    return [Case("a bug in twinrig: traceback, the bug line, exit 70", bug, "succeed"),
            Case("a surrogate saved by an older version", older_surrogate, must=("gp", "older version")),
            Case("report.json that is not JSON", broken_report, must=("report.json", "not valid JSON"))]


def success_cases() -> list[Case]:
    def identify_twice(w):
        assert main(["identify", "raw", "-o", "raw/first.csv"]) == 0
        return ["identify", "raw", "-o", "raw/second.csv"]

    def own_folder(w):
        argv = ["rig", "simulate", "c.csv", "-o", "sim", "--duration", "0.05", "--settle", "0.01", "--quiet"]
        assert main(argv) == 0
        return argv + ["--overwrite"]

    def own_surrogate(w):
        return ["surrogate", "train", "ds.parquet", "-o", "gp", "--overwrite"]

    def own_file(w):
        return ["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40", "-o",
                "out.json"]

    def diag_json(w):
        return ["diagnose", "m.csv", "--only", "interface_compliance", "--json", "d.json", "--no-progress"]
    return [Case("identify into its raw folder twice", identify_twice, "succeed", may_change=("raw",)),
            Case("overwrite twinrig's own folder", own_folder, "succeed", may_change=("sim",), seconds=120),
            Case("overwrite twinrig's own surrogate", own_surrogate, "succeed", may_change=("gp",), seconds=120),
            Case("a new JSON file", own_file, "succeed", may_change=("out.json",)),
            Case("diagnose writes strict JSON", diag_json, "succeed", may_change=("d.json",), seconds=300)]


def assets_folder(base: Path) -> Path:
    folder = base / "assets"
    folder.mkdir()
    tiny_dataset(folder / "ds.parquet")
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["surrogate", "train", str(folder / "ds.parquet"), "-o", str(folder / "gp")]) == 0
        assert main(["rig", "simulate", "--quiet", "--duration", "0.05", "--settle", "0.01", "-o",
                     str(folder / "run"), str(_write(folder / "c.csv", "temperature_C,force_N,frequency_Hz\n"
                                                                      "30,1200,40\n"))]) == 0
    raw_test(folder / "raw")
    _write(folder / "m.csv", MEASURED)
    _write(folder / "p.csv", "temperature_C,force_N\n50,1200\n")
    _write(folder / "pts.csv", "temperature_C,force_N,frequency_Hz\n30,1200,40\n")
    return folder


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def all_cases() -> list[Case]:
    return (path_cases() + chunk_cases() + effect_cases() + api_cases() + drivetrain_cases() + boundary_cases()
            + success_cases())
