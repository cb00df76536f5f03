"""A campaign of hostile cases against the command line and the Python API, counted by outcome.

    python benchmarks/hostile_campaign.py [--only SUBSTRING] [--part first|more] [--list]

The cases are those of ``hostile_cases.py`` (paths, chunk folders and locks, user effects, API arguments) and
``hostile_inputs.py`` (concurrent runs, inputs that are not regular files, hooks returning every numeric type,
report.json fields of every JSON type, impossible configurations, surrogates and their machine, measurements).
Each case builds a fresh folder holding a user's files and valid inputs, runs one command
(``studies.cli.main.main``) or one API call in this process under a time limit, and is judged:

- ``clean refusal``: exit code 2, one ``twinrig: error:`` line naming what the case says it must;
- ``vague refusal``: refused cleanly but without naming it;
- ``ok``: a case that must succeed did, and wrote strict JSON where it wrote JSON;
- ``traceback``: an exception escaped (or ``Traceback`` printed); from the Python API only an
  ``InputError`` is a clean refusal (a bare ``ValueError`` or ``TypeError`` is not);
- ``silent wrong``: a case that must be refused ran to exit 0 (or a success wrote NaN into JSON);
- ``data loss``: a file or folder there before the run (a user's, or an input) changed or went, or a
  scenario found a file it must keep gone or a finished output off its recorded hashes;
- ``hang``: past the case's time limit.

Data loss, silent wrong, traceback and hang must all be 0. The counts print at the end.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import signal
import sys
import tempfile
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hostile_cases import Case, all_cases, assets_folder
from hostile_inputs import DataLoss, more_cases

from physics.numerics.checks import InputError
from studies.cli.main import main


def snapshot(folder: Path) -> dict:
    out = {}
    for root, dirs, files in os.walk(folder, followlinks=False):
        for name in dirs + files:
            p = Path(root) / name
            rel = str(p.relative_to(folder))
            if p.is_symlink():
                out[rel] = ("link", os.readlink(p))
            elif p.is_file():
                out[rel] = ("file", p.read_bytes())
            else:
                out[rel] = ("dir", None)
    return out


class Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise Timeout()


def run_case(case: Case, assets: Path) -> tuple[str, str]:
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for item in assets.iterdir():
            (shutil.copytree if item.is_dir() else shutil.copy)(item, work / item.name)
        (work / "thesis.docx").write_text("two years of work")
        (work / "results").mkdir()
        (work / "results" / "summary.md").write_text("my notes")
        cwd = os.getcwd()
        os.chdir(work)
        try:
            action = case.setup(work)
            before = snapshot(work)
            err, out = io.StringIO(), io.StringIO()
            signal.signal(signal.SIGALRM, _alarm)
            signal.alarm(case.seconds)
            code, escaped = None, None
            try:
                with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), warnings.catch_warnings():
                    warnings.simplefilter("default")
                    if callable(action):
                        try:
                            result = action()  # an API call, or a scenario returning the exit code of its last run
                            code = result if isinstance(result, int) and not isinstance(result, bool) else 0
                        except InputError as error:  # the one clean refusal of the Python API
                            print(f"twinrig: error: {error}", file=sys.stderr)
                            code = 2
                    else:
                        code = main([str(a) for a in action])
            except Timeout:
                return "hang", f"past {case.seconds} s"
            except DataLoss as error:
                return "data loss", str(error)[:300]
            except SystemExit as error:
                code = error.code
            except BaseException as error:  # noqa: BLE001 - the campaign counts what escapes
                escaped = f"{type(error).__name__}: {error}"
            finally:
                signal.alarm(0)
            after = snapshot(work)
        finally:
            os.chdir(cwd)
        lost = [k for k, v in before.items() if after.get(k) != v and not any(
            k == m or k.startswith(m + os.sep) for m in case.may_change)]
        if lost:
            return "data loss", f"changed or removed: {lost[:3]}"
        text = err.getvalue()
        if escaped or "Traceback" in text:
            return "traceback", escaped or text[-300:]
        lines = [line for line in text.strip().split("\n") if line]
        if case.expect == "succeed":
            if code != 0:
                return "unexpected refusal", (lines or ["(no message)"])[-1][:300]
            for k, v in after.items():
                if k.endswith(".json") and v[0] == "file" and k not in before:
                    try:
                        json.loads(v[1], parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
                    except ValueError as error:
                        return "silent wrong", f"{k}: not strict JSON ({error})"
            return "ok", ""
        if code == 0:
            return "silent wrong", "ran to exit 0"
        if code != 2 or not lines or not lines[-1].startswith("twinrig: error: "):
            return "traceback", f"exit {code}: {text[-300:]}"
        if not all(str(w) in lines[-1] for w in case.must):
            return "vague refusal", lines[-1][:300]
        return "clean refusal", lines[-1][:200]


def every_case() -> list[Case]:
    return all_cases() + more_cases()


def run(only: str | None = None, cases: list[Case] | None = None) -> dict:
    cases = [c for c in (every_case() if cases is None else cases) if only is None or only in c.name]
    counts: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as base:
        assets = assets_folder(Path(base))
        for i, case in enumerate(cases, 1):
            outcome, detail = run_case(case, assets)
            counts[outcome] = counts.get(outcome, 0) + 1
            print(f"{i:3d} {outcome:18s} {case.name}" + (f"\n      {detail}" if outcome not in (
                "clean refusal", "ok") else ""), flush=True)
    print(f"\n{len(cases)} cases: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    return counts


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", help="run the cases whose name holds this")
    parser.add_argument("--list", action="store_true", help="list the cases and stop")
    parser.add_argument("--part", choices=("first", "more"), help="only the first cases, or only the more recent ones")
    options = parser.parse_args()
    if options.list:
        for c in every_case():
            print(c.name)
        sys.exit(0)
    part = {"first": all_cases, "more": more_cases}.get(options.part)
    counts = run(options.only, None if part is None else part())
    bad = {k: v for k, v in counts.items() if k in ("data loss", "silent wrong", "traceback", "hang")}
    sys.exit(1 if bad else 0)
