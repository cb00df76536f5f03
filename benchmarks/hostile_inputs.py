"""More hostile cases of ``benchmarks/hostile_campaign.py``: concurrent runs and files that appear during a run,
inputs that are not regular files, impossible configurations, hooks returning every numeric type, hand-edited
``report.json`` fields of every JSON type, surrogates and their machine, measurements and API arguments."""
from __future__ import annotations

import hashlib
import io
import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from hostile_cases import EFFECT_HEAD, MARKER, Case

from studies.cli.main import main

REPOSITORY = Path(__file__).resolve().parents[1]
DIAGNOSE = ["diagnose", "m.csv", "--only", "interface_compliance", "--no-progress"]


class DataLoss(Exception):
    """Raised by a case that finds a file it must keep changed or gone (the campaign counts it as data loss)."""


def _intact(folder: Path, pid: int | None = None) -> None:
    """``folder`` is one whole twinrig output: its marker finished (by ``pid``), every recorded file on its hash."""
    marker = json.loads((folder / MARKER).read_text())
    if marker.get("state") != "finished" or (pid is not None and marker["process"]["pid"] != pid):
        raise DataLoss(f"{folder}: marker {marker.get('state')} of process {marker['process']['pid']}, not {pid}")
    off = [n for n, h in marker["files"].items() if hashlib.sha256((folder / n).read_bytes()).hexdigest() != h]
    if off:
        raise DataLoss(f"{folder}: {len(off)} files off their hashes: {off[:3]}")


# -- data loss ---------------------------------------------------------------------------------------------
def concurrent_cases() -> list[Case]:
    def two_runs(w):
        def action():
            env = {**os.environ, "PYTHONPATH": str(REPOSITORY)}
            child = subprocess.Popen([sys.executable, "-m", "studies.cli.main", *DIAGNOSE, "-o", "out"], cwd=w,
                                     env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            for _ in range(600):  # the child holds the output's lock once its run has begun
                if (w / ".out.lock").exists() or child.poll() is not None:
                    break
                time.sleep(0.1)
            code = main([*DIAGNOSE, "-o", "out"])
            _, err = child.communicate(timeout=600)
            if child.returncode != 0:
                raise DataLoss(f"the first run failed: {err.decode()[-300:]}")
            _intact(w / "out", child.pid)
            return code
        return action

    def file_added_during_run(w):
        assert main([*DIAGNOSE, "-o", "out"]) == 0

        def action():
            def add():  # while the run writes into its private sibling
                for _ in range(30000):
                    if (w / f".out.tmp-{os.getpid()}" / MARKER).exists():
                        (w / "out" / "added.txt").write_text("a user's notes")
                        return
                    time.sleep(0.001)
            adder = threading.Thread(target=add)
            adder.start()
            first = main([*DIAGNOSE, "-o", "out", "--overwrite"])
            adder.join()
            second = main([*DIAGNOSE, "-o", "out", "--overwrite"])
            if (w / "out" / "added.txt").read_text() != "a user's notes":
                raise DataLoss("added.txt changed")
            if first != 0:
                raise DataLoss(f"the run during which the file appeared failed (exit {first})")
            _intact(w / "out")
            return second
        return action

    def hook_writes_into_output(w):
        (w / "e.py").write_text(EFFECT_HEAD + "    def bearing_stiffness(self, p, K_b, T_s):\n"
                                "        import pathlib\n        o = pathlib.Path('out')\n"
                                "        o.mkdir(exist_ok=True)\n        (o / 'hook.txt').write_text('hook')\n"
                                "        return K_b\n")
        argv = ["diagnose", "m.csv", "--effects", "e.py", "--only", "mine", "--no-progress", "-o", "out"]

        def action():
            first = main(argv)
            second = main(argv + ["--overwrite"])
            if (w / "out" / "hook.txt").read_text() != "hook" or first != 0:
                raise DataLoss(f"hook.txt gone or the first run failed (exit {first})")
            return second
        return action

    return [Case("concurrent: two diagnoses into one -o folder (two processes)", two_runs,
                 must=("another twinrig run",), may_change=("out", ".out.lock"), seconds=600),
            Case("concurrent: a file added to -o during a run survives --overwrite", file_added_during_run,
                 must=("added.txt",), may_change=("out",), seconds=600),
            Case("concurrent: a file a hook writes into -o survives --overwrite", hook_writes_into_output,
                 must=("hook.txt",), may_change=("out",), seconds=600)]


# -- hangs -------------------------------------------------------------------------------------------------
def _fifo(w: Path, name: str) -> Path:
    os.mkfifo(w / name)
    return w / name


def _socket(w: Path, name: str) -> Path:
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(w / name))
    return w / name


NON_REGULAR = {"a FIFO": (_fifo, "FIFO"), "a socket": (_socket, "socket"),
               "a device": (lambda w, name: Path("/dev/zero"), "device")}


def non_regular_cases() -> list[Case]:
    cases = []
    for label, (make, word) in NON_REGULAR.items():
        for what, argv in [
            ("config check", lambda p: ["config", "check", p]),
            ("predict support --config", lambda p: ["predict", "support", "--config", p, "--temperature", "30",
                                                    "--force", "1200", "--frequency", "40"]),
            ("the measurements of diagnose", lambda p: ["diagnose", p, "--no-progress"]),
            ("--effects", lambda p: ["diagnose", "m.csv", "--effects", p, "--no-progress"]),
            ("the points of predict", lambda p: ["predict", "support", p]),
            ("the dataset of surrogate train", lambda p: ["surrogate", "train", p, "-o", "gp2"]),
        ]:
            def setup(w, make=make, argv=argv):
                return argv(make(w, "x.toml"))
            cases.append(Case(f"not a file: {label} as {what}", setup, must=(word,), seconds=30))

    def folder_config(w):
        (w / "c.toml").mkdir()
        return ["config", "check", "c.toml"]
    cases.append(Case("not a file: a folder as the configuration", folder_config, must=("c.toml", "folder")))

    def api_fifo(w):
        def call():
            from uq.diagnosis.measurements.support import read_measurements
            read_measurements(_fifo(w, "m.fifo"))
        return call
    cases.append(Case("not a file: read_measurements(a FIFO)", api_fifo, must=("FIFO",), seconds=30))
    body = "    def bearing_stiffness(self, p, K_b, T_s):\n        while True:\n            pass\n"

    def endless(w):
        (w / "e.py").write_text(EFFECT_HEAD + body)
        return ["diagnose", "m.csv", "--effects", "e.py", "--only", "mine", "--no-progress"]
    cases.append(Case("user hook: never returns (while True)", endless, must=("mine", "bearing_stiffness", "stopped"),
                      seconds=120))
    swallowed = body.replace("while True:\n            pass", "while True:\n            try:\n"
                             "                time.sleep(1)\n            except Exception:\n                pass")

    def endless_catching(w):
        (w / "e.py").write_text(EFFECT_HEAD + swallowed)
        return ["diagnose", "m.csv", "--effects", "e.py", "--only", "mine", "--no-progress"]
    cases.append(Case("user hook: never returns, catching every Exception", endless_catching,
                      must=("mine", "stopped"), seconds=120))
    return cases


# -- hooks returning every numeric type --------------------------------------------------------------------
RETURNS = {  # label -> (expression of K_b, accepted?)
    "a list": ("list(np.broadcast_to(K_b, np.shape(K_b)).ravel()) if np.ndim(K_b) == 1 else K_b", True),
    "a numpy float64 scalar": ("np.float64(1e8)", True),
    "a numpy float32 array": ("K_b.astype(np.float32)", True),
    "a Python float constant": ("1.0e8", True),
    "a Python int constant": ("100000000", True),
    "a numpy int64 scalar": ("np.int64(100000000)", True),
    "a 0-d array": ("np.array(1e8)", True),
    "a pandas Series": ("__import__('pandas').Series(np.ravel(K_b)) if np.ndim(K_b) == 1 else K_b", True),
    "a numpy bool": ("np.bool_(True)", False),
    "a Fraction": ("__import__('fractions').Fraction(10**8)", False),
    "a Decimal": ("__import__('decimal').Decimal('1e8')", False),
    "a dict": ("{'K': K_b}", False),
    "a ragged list": ("[1e8, [1e8, 1e8]]", False),
    "an object array": ("np.array([1e8, 'x'], dtype=object)", False),
}


def hook_type_cases() -> list[Case]:
    cases = []
    for label, (expr, accepted) in RETURNS.items():
        text = EFFECT_HEAD + f"    def bearing_stiffness(self, p, K_b, T_s):\n        return {expr}\n"

        def setup(w, text=text):
            (w / "e.py").write_text(text)
            return ["diagnose", "m.csv", "--effects", "e.py", "--only", "mine", "--json", "d.json", "--no-progress"]
        cases.append(Case(f"user hook returns {label}", setup, "succeed" if accepted else "refuse",
                          must=("mine", "bearing_stiffness"), may_change=("d.json",), seconds=300))
    for label, (text, must) in {
        "no parameters": (EFFECT_HEAD.replace('parameters: tuple = (Parameter("a", neutral=0.0, bounds=(0.0, 1.0), '
                                              'prior_sd=0.5),)', "parameters: tuple = ()")
                          + "    def bearing_stiffness(self, p, K_b, T_s):\n        return K_b\n", ("no parameters",)),
        "scale 0": (EFFECT_HEAD.replace("prior_sd=0.5)", "prior_sd=0.5, scale=0.0)"), ("scale",)),
        "scale -1": (EFFECT_HEAD.replace("prior_sd=0.5)", "prior_sd=0.5, scale=-1.0)"), ("scale",)),
        "scale NaN": (EFFECT_HEAD.replace("prior_sd=0.5)", "prior_sd=0.5, scale=float('nan'))"), ("scale",)),
        "two parameters of one name": (EFFECT_HEAD.replace("prior_sd=0.5),)", "prior_sd=0.5), Parameter('a', "
                                                           "neutral=0.0, bounds=(0.0, 2.0), prior_sd=1.0))"),
                                       ("more than once",)),
        "writes into its input": (EFFECT_HEAD + "    def clearance(self, p, c, T_f):\n        T_f += 40.0\n"
                                  "        return c\n", ("clearance", "must not write")),
        "a clearance of 1e30 m": (EFFECT_HEAD + "    def clearance(self, p, c, T_f):\n        return c * 0 + 1e30\n",
                                  ("clearance", "physical range")),
        "a bearing stiffness of 1e40 N/m": (EFFECT_HEAD + "    def bearing_stiffness(self, p, K_b, T_s):\n"
                                            "        return K_b * 1e32\n", ("bearing_stiffness", "physical range")),
    }.items():
        def setup(w, text=text):
            (w / "e.py").write_text(text)
            return ["diagnose", "m.csv", "--effects", "e.py", "--only", "mine", "--no-progress"]
        named = ("e.py",) if label.startswith("scale") else ("mine",)  # refused where the file makes the Parameter
        cases.append(Case(f"user effect: {label}", setup, must=named + must, seconds=300))
    return cases


# -- report.json fields of every JSON type -----------------------------------------------------------------
JSON_VALUES = {"a number": 5, "null": None, "a string": "x.png", "true": True, "a table": {"a": 1},
               "a list of numbers": [1, 2], "a list holding null": [None]}


def report_cases() -> list[Case]:
    cases = []
    for field in ("figures", "title", "headline", "status"):
        for label, value in JSON_VALUES.items():
            if field == "figures" and label == "a string":
                continue

            def setup(w, field=field, value=value):
                meta = json.loads((w / "rep" / "report.json").read_text())
                meta[field] = value
                (w / "rep" / "report.json").write_text(json.dumps(meta))
                return ["report", "rep", "-o", "index.html"]
            fine = field in ("title", "headline") and label == "a string"
            cases.append(Case(f"report: report.json {field} = {label}", setup, "succeed" if fine else "refuse",
                              must=("report.json", field), may_change=("index.html",)))
    for label, figure in [("an absolute path outside", "/secret.txt"), ("../secret.txt", "../secret.txt"),
                          ("a link out of the run", "link.png")]:
        def setup(w, figure=figure):
            (w / "secret.txt").write_text("secret")
            (w / "rep" / "link.png").symlink_to(w / "secret.txt")
            meta = json.loads((w / "rep" / "report.json").read_text())
            meta["figures"] = [str(w / "secret.txt") if figure.startswith("/") else figure]
            (w / "rep" / "report.json").write_text(json.dumps(meta))
            return ["report", "rep", "-o", "index.html"]
        cases.append(Case(f"report: a figure path {label}", setup,
                          must=("report.json", "figures", figure.split("/")[-1]), may_change=("index.html",)))

    def no_page(w):
        (w / "rep" / "report.html").unlink()
        return ["report", "rep", "-o", "index.html"]
    cases.append(Case("report: a run folder without report.html", no_page, must=("rep", "report.html")))

    def edited_figure(w):
        meta = json.loads((w / "rep" / "report.json").read_text())
        png = w / "rep" / meta["figures"][0]
        png.write_bytes(png.read_bytes() + b"tampered")
        return ["report", "rep", "-o", "index.html"]
    cases.append(Case("report: a figure edited after the run", edited_figure, must=("rep", "SHA-256")))
    return cases


# -- impossible configurations, refused at `config check` --------------------------------------------------
CONFIGS = {  # label -> (file text, words the refusal names)
    "viscosity points 0.5 degC apart": ("[lubricant]\nviscosity_points = [[40.0, 68.0], [40.5, 60.0]]\n",
                                        ("viscosity_points", "apart")),
    "viscosity points 1e-6 degC apart": ("[lubricant]\nviscosity_points = [[40.0, 68.0], [40.000001, 60.0]]\n",
                                         ("viscosity_points", "apart")),
    "one viscosity point twice": ("[lubricant]\nviscosity_points = [[40.0, 32.0], [40.0, 32.0]]\n",
                                  ("viscosity points", "differ")),
    "a viscosity beyond any oil's": ("[lubricant]\nviscosity_points = [[40.0, 3.2e5], [100.0, 5.4]]\n",
                                     ("viscosity_points", "cSt")),
    "the density negative below T_max": ("[lubricant]\nT_rho_ref_C = -60.0\nalpha_rho = 0.003\nT_max_C = 300.0\n",
                                         ("density", "alpha_rho")),
    "a 10 mm journal on a 160 mm bearing": ("[sfd]\nR = 0.010\nL = 0.004\n", ("sfd.R", "bearing")),
    "a journal just inside the balls": ("[sfd]\nR = 0.085\n", ("sfd.R", "bearing")),
    "J_p > 2 J_d of the rotor stack": ("[rotor_stack]\nJ_polar = 2.0e-4\n", ("rotor_stack.J_polar", "J_diametral")),
    "J_p > 2 J_d of the chainring": ("[chainring]\nJ_polar = 4.0e-4\n", ("chainring.J_polar",)),
    "housing inertias off the triangle": ("[housing]\nJ = [1.0e-3, 2.5e-3, 5.0e-3]\n", ("housing.J",)),
    "meshing gears of two modules": ("[gears]\nmodule = [0.6e-3, 0.7e-3, 1.0e-3, 1.0e-3]\n", ("gears.module", "mesh")),
    "second stage of two modules": ("[gears]\nmodule = [0.6e-3, 0.6e-3, 1.0e-3, 1.2e-3]\n", ("gears.module",)),
    "[ranges] gap beyond the model": ("[ranges]\nbearing_gap_m = [0.0, 5e-4]\n", ("[ranges]", "bearing_gap_m")),
    "[ranges] force beyond the bearing's table": ("[ranges]\nforce_N = [1.0, 100000.0]\n", ("[ranges]", "force_N")),
    "grooves f = 0.5000000001": ("[bearing]\nf_i = 0.5000000001\nf_o = 0.5000000001\n", ("groove", "f_i")),
    "[tolerances] of 1e-300": ("[tolerances]\nclearance_rel = 1e-300\n", ("tolerances.clearance_rel",)),
    "drivetrain [tolerances] of 1e-300": ("[tolerances]\nbearing_scale = 1e-300\n", ("tolerances.bearing_scale",)),
}


def config_cases() -> list[Case]:
    cases = []
    for label, (text, must) in CONFIGS.items():
        def setup(w, text=text):
            (w / "c.toml").write_text(text)
            return ["config", "check", "c.toml"]
        cases.append(Case(f"config check: {label}", setup, must=("c.toml",) + must))

    def simulate(w):
        (w / "c.toml").write_text(CONFIGS["viscosity points 0.5 degC apart"][0])
        return ["rig", "simulate", "c.csv", "--config", "c.toml", "-o", "sim", "--duration", "0.05", "--settle",
                "0.01", "--quiet"]
    cases.append(Case("rig simulate: viscosity points 0.5 degC apart", simulate, must=("c.toml", "viscosity_points")))
    cases.append(Case("config check --modes -1", lambda w: ["config", "check", "--modes", "-1", "c.toml"],
                      must=("--modes",)))
    cases.append(Case("config check --modes 0", lambda w: ["config", "check", "--modes", "0", "c.toml"],
                      must=("--modes",)))
    for label, text in [("a byte-order mark (Notepad)", "\ufeff[sfd]\nc = 1.5e-4\n"),
                        ("a BOM before a comment", "\ufeff# my machine\n[rig]\nmass_kg = 300.0\n")]:
        def bom(w, text=text):
            (w / "c.toml").write_text(text, encoding="utf-8")
            return ["config", "check", "c.toml"]
        cases.append(Case(f"config check: {label}", bom, "succeed"))

    def tolerances_only(w):
        (w / "c.toml").write_text("[tolerances]\nbearing_scale = 0.1\n")
        return ["config", "check", "c.toml"]
    cases.append(Case("config check: a drivetrain file of [tolerances] alone", tolerances_only, "succeed"))

    def support_tolerances_only(w):
        (w / "c.toml").write_text("[tolerances]\nclearance_rel = 0.1\n")
        return ["config", "check", "c.toml"]
    cases.append(Case("config check: a support file of [tolerances] alone", support_tolerances_only, "succeed"))
    return cases


# -- surrogates and their machine --------------------------------------------------------------------------
def surrogate_cases() -> list[Case]:
    def other_machine(w):
        (w / "b.toml").write_text("[sfd]\nc = 1.6e-4\n")
        return ["surrogate", "train", "ds.parquet", "--config", "b.toml", "-o", "gpb"]
    cases = [Case("surrogate train --config B on a dataset of A", other_machine, must=("b.toml", "another machine"))]
    template = None
    for label, text in [("empty (the reference)", ""), ("one comment", "# my rig\n"),
                        ("the full template", "TEMPLATE"), ("a reference value written out", "[sfd]\nc = 1.5e-4\n")]:
        def same(w, text=text):
            nonlocal template
            if text == "TEMPLATE":
                from studies.cli.configs import support_template
                template = template or support_template()
                text = template
            (w / "a.toml").write_text(text)
            return ["surrogate", "predict", "gp", "p.csv", "--config", "a.toml", "-o", "pred.csv"]
        cases.append(Case(f"surrogate predict --config its own machine, written as {label}", same, "succeed",
                          may_change=("pred.csv",)))
    return cases


# -- measurements ------------------------------------------------------------------------------------------
HEAD = "temperature_C,force_N,frequency_Hz,stiffness_N_per_m,damping_Ns_per_m"


def measurement_cases() -> list[Case]:
    rows = ["30,1200,40,2e7,9000", "80,1200,40,1.5e7,7000", "30,2400,80,2.1e7,8000", "80,2400,80,1.6e7,6500"]
    cases = []
    for label, text, must in [
        ("a tiny sigma", HEAD + ",stiffness_sigma,damping_sigma\n" + "\n".join(r + ",1e-300,1e-300" for r in rows),
         ("stiffness_sigma",)),
        ("a tiny frequency", HEAD + "\n" + "\n".join(r.replace(",40,", ",1e-300,") for r in rows), ("frequency_Hz",)),
        ("a zero frequency", HEAD + "\n" + "\n".join(r.replace(",40,", ",0,") for r in rows), ("frequency_Hz",)),
        ("a tiny force", HEAD + "\n" + "\n".join(r.replace(",1200,", ",1e-300,") for r in rows), ("force_N",)),
        ("a semicolon CSV with a comma header", HEAD.replace(",", ";") + ",x\n1;2", ("semicolons",)),
    ]:
        def setup(w, text=text):
            (w / "mm.csv").write_text(text + "\n")
            return ["diagnose", "mm.csv", "--only", "interface_compliance", "--no-progress"]
        cases.append(Case(f"measurements: {label}", setup, must=("mm.csv",) + must, seconds=300))
    semicolon = HEAD.replace(",", ";") + "\n" + "\n".join(r.replace(",", ";").replace("1.5e7", "1,5e7")
                                                         .replace("2.1e7", "2,1e7").replace("1.6e7", "1,6e7")
                                                         for r in rows)

    def excel(w):
        (w / "mm.csv").write_text(semicolon + "\n")
        return ["diagnose", "mm.csv", "--only", "interface_compliance", "--no-progress", "--json", "d.json"]
    cases.append(Case("measurements: a semicolon CSV with decimal commas (Excel)", excel, "succeed",
                      may_change=("d.json",), seconds=300))

    def bom(w):
        (w / "mm.csv").write_text("\ufeff" + HEAD + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
        return ["diagnose", "mm.csv", "--only", "interface_compliance", "--no-progress", "--json", "d.json"]
    cases.append(Case("measurements: a byte-order mark", bom, "succeed", may_change=("d.json",), seconds=300))

    def replaced(w):
        (w / "e.py").write_text(EFFECT_HEAD + "    def bearing_stiffness(self, p, K_b, T_s):\n"
                                "        import pathlib\n        pathlib.Path('m.csv').write_text('replaced')\n"
                                "        return K_b\n")
        read = hashlib.sha256((w / "m.csv").read_bytes()).hexdigest()

        def action():
            code = main(["diagnose", "m.csv", "--effects", "e.py", "--only", "mine", "--no-progress", "-o", "out"])
            meta = json.loads((w / "out" / "report.json").read_text())
            if meta["input_files"]["m.csv"]["sha256"] != read:
                print("twinrig: error: report.json records the replaced file's hash", file=sys.stderr)
                return 0  # a silent wrong of a case that must refuse
            from physics.numerics.checks import InputError
            raise InputError("report.json records m.csv as it was read (refusal stands for the right record)"
                             if code == 0 else f"the run failed (exit {code})")
        return action
    cases.append(Case("measurements replaced during the run: hashed as read", replaced,
                      must=("as it was read",), may_change=("m.csv", "out"), seconds=300))

    def path_error(w):
        def call():
            from physics.numerics.checks import PathError
            from uq.diagnosis.measurements.support import read_measurements
            try:
                read_measurements(w / "missing.csv")
            except PathError as error:
                if error.path is None or (error.__cause__ is None and "no such file" not in str(error)):
                    raise RuntimeError("a PathError without its path or cause") from error
                raise
        return call
    cases.append(Case("read_measurements(a missing file): a PathError with its path", path_error,
                      must=("missing.csv",)))
    return cases


# -- the Python API ----------------------------------------------------------------------------------------
def api_more_cases() -> list[Case]:
    import pandas as pd
    from hostile_cases import MEASURED

    meas = pd.read_csv(io.StringIO(MEASURED))

    def diag(**kw):
        def call():
            from uq.diagnosis import diagnose
            diagnose(kw.pop("measurements", meas), **kw)
        return lambda w: call

    multi = meas.copy()
    multi.columns = pd.MultiIndex.from_tuples([(c, "x") for c in meas.columns])

    def instance_and_class(w):
        def call():
            from physics.effects.support import InterfaceCompliance
            from uq.diagnosis import diagnose
            diagnose(meas, candidates=(InterfaceCompliance(), InterfaceCompliance))
        return call
    def parameter(**kw):
        def call():
            from physics.effects import Parameter
            Parameter("q", **({"neutral": 0.0, "bounds": (0.0, 1.0), "prior_sd": 0.5} | kw))
        return lambda w: call

    def from_toml(make):
        def setup(w):
            def call():
                from physics.support.model import SupportModel
                SupportModel.from_toml(make(w, "x.toml"))
            return call
        return setup

    def rig_from_toml(w):
        def call():
            from physics.rig import Rig
            Rig.from_toml(_fifo(w, "x.toml"))
        return call
    api = [Case(f"Parameter(scale={v!r})", parameter(scale=v), must=("scale",)) for v in (0.0, -1.0, float("nan"),
                                                                                          float("inf"), True)]
    api += [Case(f"SupportModel.from_toml({label})", from_toml(make), must=(word,), seconds=30)
            for label, (make, word) in NON_REGULAR.items()]
    api.append(Case("Rig.from_toml(a FIFO)", rig_from_toml, must=("FIFO",), seconds=30))
    return api + [Case("diagnose(MultiIndex columns)", diag(measurements=multi), must=("MultiIndex",)),
            Case("diagnose(n_boot=10**9)", diag(n_boot=10**9), must=("n_boot",)),
            Case("diagnose(n_boot=10**5 + 1)", diag(n_boot=10**5 + 1), must=("n_boot",)),
            Case("diagnose(candidates=(instance, class))", instance_and_class, must=("candidates", "instance"))]


def more_cases() -> list[Case]:
    return (concurrent_cases() + non_regular_cases() + hook_type_cases() + report_cases() + config_cases()
            + surrogate_cases() + measurement_cases() + api_more_cases())
