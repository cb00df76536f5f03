"""Property-based tests of what twinrig must never do: touch what it does not own, or rank nonsense.

Three families drawn by hypothesis, beside :mod:`tests.studies.cli.test_fuzz`:

- paths: an output that is a symbolic link (to a user's file or folder), that goes through ``NAME/..``,
  that is one of the command's inputs, a pre-existing ``<out>.chunks`` (a user's folder, a link, a file,
  a forged marker), a folder whose marker is forged (wrong hashes, the old form, another writer, any
  state). Each run must exit 2 with one ``twinrig: error:`` line, and leave the folder byte for byte;
- user effects: a hook returning NaN or inf, the wrong shape, complex numbers, a wrong sign, text,
  raising, or taking too long: an :class:`physics.effects.hooks.EffectError` naming effect and hook;
- ``diagnose()`` arguments: an :class:`physics.numerics.checks.InputError` naming the argument,
  before any work.
"""
import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from physics.effects import BaseEffect, EffectValues, Parameter, hooks
from physics.effects.hooks import EffectError
from physics.numerics.checks import InputError
from physics.numerics.files import MARKER
from tests.helpers import WRITERS, filled_args, run_clean_failure

NAMES = st.text(st.characters(codec="utf-8", categories=("L", "N")), min_size=1, max_size=8)


FUZZ = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _user_things(work: Path) -> tuple[Path, Path]:
    afile = work / "thesis.docx"
    afile.write_text("two years of work")
    folder = work / "results"
    folder.mkdir()
    (folder / "summary.md").write_text("my notes")
    return afile, folder


@FUZZ
@given(writer=st.sampled_from(WRITERS), to_folder=st.booleans(), overwrite=st.booleans(), name=NAMES)
def test_symlinked_outputs_are_refused(capsys, assets, writer, to_folder, overwrite, name):
    argv, _ = writer
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        afile, folder = _user_things(work)
        link = work / name
        link.symlink_to(folder if to_folder else afile, target_is_directory=to_folder)
        argv_link = filled_args(argv, assets, o=link) + (["--overwrite"] if overwrite else [])
        run_clean_failure(capsys, argv_link, work, link)


@FUZZ
@given(writer=st.sampled_from(WRITERS), name=NAMES, depth=st.integers(1, 3))
def test_outputs_through_name_dotdot_are_refused(capsys, assets, writer, name, depth):
    argv, _ = writer
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        output = work.joinpath(*["ghost"] * depth, "..", name)
        run_clean_failure(capsys, filled_args(argv, assets, o=output), work, "ghost")


SAME_AS_INPUT = [
    (["diagnose", "{m}", "--json", "{m}"], "m"),
    (["diagnose", "{m}", "-o", "{work}"], "m"),
    (["predict", "support", "{p}", "-o", "{p}"], "p"),
    (["identify", "{raw}", "-o", "{raw}/t.csv"], "raw"),
    (["surrogate", "predict", "{gp}", "{p}", "-o", "{p}"], "p"),
    (["surrogate", "train", "{ds}", "-o", "{work}"], "ds"),
    (["surrogate", "validate", "{gp}", "{ds}", "--plot", "{ds}"], "ds"),
    (["rig", "simulate", "{c}", "-o", "{c}"], "c"),
    (["report", "{run}", "-o", "{run}"], "run"),
]


@FUZZ
@given(case=st.sampled_from(SAME_AS_INPUT), through_link=st.booleans())
def test_an_output_that_is_an_input_is_refused(capsys, assets, case, through_link):
    import shutil

    argv, _ = case
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for name in ("m.csv", "p.csv", "c.csv", "ds.parquet"):
            shutil.copy(assets / name, work / name)
        for name in ("raw", "gp"):
            shutil.copytree(assets / name, work / name)
        (work / "run").mkdir()
        (work / "run" / "report.json").write_text("{}")
        paths = dict(m=work / "m.csv", p=work / "p.csv", c=work / "c.csv", ds=work / "ds.parquet", raw=work / "raw",
                     gp=work / "gp", run=work / "run", work=work)
        args = [a.format(**paths) for a in argv]
        if through_link:  # the same file under another name
            (work / "alias").symlink_to(Path(args[-1]).parent)
            args[-1] = str(work / "alias" / Path(args[-1]).name)
        run_clean_failure(capsys, args + ["--overwrite"], work)


@FUZZ
@given(kind=st.sampled_from(["users-folder", "empty-folder", "link", "file", "forged"]), name=NAMES,
       overwrite=st.booleans())
def test_a_pre_existing_chunk_folder_is_left_alone(capsys, kind, name, overwrite):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        out = work / f"{name}.parquet"
        chunks = work / f"{name}.parquet.chunks"
        target = work / "elsewhere"
        target.mkdir()
        (target / "keep.txt").write_text("mine")
        if kind == "link":
            chunks.symlink_to(target, target_is_directory=True)
        elif kind == "file":
            chunks.write_text("mine")
        else:
            chunks.mkdir()
            if kind != "empty-folder":
                (chunks / "chunk-000000.parquet").write_text("my own file of that name")
            if kind == "forged":
                (chunks / MARKER).write_text(json.dumps({"written_by": "twinrig", "files": {
                    "chunk-000000.parquet": "0" * 64}}))
        argv = ["dataset", "generate", "--n", "8", "--no-progress", "-o", out] + (["--overwrite"] if overwrite else [])
        run_clean_failure(capsys, argv, work, chunks)


MARKERS = st.fixed_dictionaries({
    "written_by": st.sampled_from(["twinrig", "someone", None]),
    "state": st.sampled_from(["finished", "running", "incomplete", "anything"]),
    "files": st.one_of(
        st.just({}), st.just([]), st.lists(st.sampled_from(["summary.md", "data.csv", "x"]), max_size=3),
        st.dictionaries(st.sampled_from(["summary.md", "data.csv"]), st.text("0123456789abcdef", min_size=0,
                                                                                max_size=64), max_size=2)),
})


@FUZZ
@given(marker=st.one_of(MARKERS, st.just("not json {"), st.just("[]")),
       writer=st.sampled_from([w for w in WRITERS if w[1] == "folder" and "study" not in w[0]]))
def test_a_forged_marker_gives_twinrig_nothing(capsys, assets, marker, writer):
    argv, _ = writer
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        _, folder = _user_things(work)
        (folder / "data.csv").write_text("secret")
        (folder / MARKER).write_text(marker if isinstance(marker, str) else json.dumps(marker))
        run_clean_failure(capsys, filled_args(argv, assets, o=folder) + ["--overwrite"], work, folder)


# -- user effects -----------------------------------------------------------------------------------------
POINTS = pd.DataFrame({"temperature_C": [30.0, 80.0, 120.0], "force_N": [1200.0, 2000.0, 800.0],
                       "frequency_Hz": [40.0, 80.0, 160.0]})
SINGLE_HOOKS = {"clearance": 1, "cage_stiffness": 1, "bearing_stiffness": 1, "film": 2}
FAULTS = ["nan", "inf", "shape", "complex", "sign", "text", "raise", "slow"]


def _faulty(value, fault: str, where: int):
    value = np.array(value, dtype=float, copy=True)
    if fault in ("nan", "inf"):
        value.flat[where % value.size] = np.nan if fault == "nan" else -np.inf
    elif fault == "shape":
        value = np.concatenate([value.ravel(), value.ravel()[:1 + where % 3]])
    elif fault == "complex":
        value = value + 1j
    elif fault == "sign":
        value = -np.abs(value)
    elif fault == "text":
        return "a value"
    elif fault == "raise":
        raise [KeyError, ZeroDivisionError, RuntimeError, AttributeError][where % 4]("the user's bug")
    elif fault == "slow":
        time.sleep(0.02)
    return value


def _effect(hook: str, fault: str, where: int):
    @dataclass(frozen=True)
    class Faulty(BaseEffect):
        name: str = "faulty"
        parameters: tuple = (Parameter("a", neutral=0.0, bounds=(0.0, 1.0), prior_sd=0.5),)

    if SINGLE_HOOKS[hook] == 2:
        def method(self, p, K, C, film):
            return _faulty(K, fault, where), C
    else:
        def method(self, p, value, *rest):
            return _faulty(value, fault, where)
    setattr(Faulty, hook, method)
    Faulty.hooks = (hook,)
    return Faulty()


@FUZZ
@given(hook=st.sampled_from(sorted(SINGLE_HOOKS)), fault=st.sampled_from(FAULTS), where=st.integers(0, 100))
def test_a_faulty_user_hook_is_refused_naming_it(hook, fault, where):
    from physics.support.model import SupportModel

    if fault == "sign" and hook == "film":
        fault = "nan"  # a film correction may take either sign
    limit = hooks.HOOK_SECONDS
    hooks.HOOK_SECONDS = 0.01
    try:
        model = SupportModel.reference().with_(effects=(EffectValues(_effect(hook, fault, where), {"a": 0.5}),))
        with pytest.raises(EffectError) as info:
            model.evaluate(POINTS)
    finally:
        hooks.HOOK_SECONDS = limit
    assert "'faulty'" in str(info.value) and hook in str(info.value)


# -- diagnose() arguments ---------------------------------------------------------------------------------
MEAS = pd.DataFrame({"temperature_C": [30.0, 80.0], "force_N": [1200.0, 1200.0], "frequency_Hz": [40.0, 40.0],
                     "stiffness_N_per_m": [2e7, 1.5e7], "damping_Ns_per_m": [9000.0, 7000.0]})
BAD_ARGUMENTS = {
    "measurements": st.one_of(st.none(), st.integers(), st.floats(), st.lists(st.integers(), max_size=3),
                              st.just(MEAS.iloc[:0])),
    "candidates": st.one_of(st.just([]), st.just(()), st.text(min_size=1, max_size=12), st.integers(), st.floats()),
    "max_effects": st.one_of(st.integers(max_value=0), st.booleans(), st.floats(allow_nan=True), st.text(max_size=3)),
    "n_boot": st.one_of(st.integers(max_value=19), st.booleans(), st.floats(), st.none()),
    "seed": st.one_of(st.integers(max_value=-1), st.floats(), st.text(max_size=3), st.booleans()),
    "discrepancy": st.one_of(st.integers(2, 9), st.text(max_size=3), st.none(), st.floats()),
}


@FUZZ
@given(data=st.data(), which=st.sampled_from(sorted(BAD_ARGUMENTS)))
def test_bad_diagnose_arguments_are_refused_before_any_work(data, which):
    from uq.diagnosis import diagnose

    value = data.draw(BAD_ARGUMENTS[which], label=which)
    kwargs = {which: value}
    measurements = kwargs.pop("measurements", MEAS)
    start = time.perf_counter()
    with pytest.raises(InputError, match=which if which != "measurements" else "measurements"):
        diagnose(measurements, **kwargs)
    assert time.perf_counter() - start < 1.0  # refused up front, not after a calibration


def test_the_harness_checks_what_it_says(tmp_path, capsys):
    """A run that does replace a user's file must fail the harness (the check can fail)."""
    target = tmp_path / "x.csv"
    target.write_text("mine")
    with pytest.raises(AssertionError):
        run_clean_failure(capsys, ["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40",
                                   "-o", target, "--overwrite"], tmp_path)
    assert os.path.exists(target)
