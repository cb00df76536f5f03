"""More hostile cases of ``benchmarks/hostile_campaign.py``: concurrent runs and files that appear during a run,
inputs that are not regular files, impossible configurations, hooks returning every numeric type, hand-edited
``report.json`` fields of every JSON type, surrogates and their machine, measurements and API arguments."""
from __future__ import annotations

import hashlib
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
            def add():
                for _ in range(3000):
                    if (w / ".out.lock").exists():
                        (w / "out" / "added.txt").write_text("a user's notes")
                        return
                    time.sleep(0.01)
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
        cases.append(Case(f"user effect: {label}", setup, must=("mine",) + must, seconds=300))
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
