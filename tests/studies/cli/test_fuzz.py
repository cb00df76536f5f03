"""Property-based test of the whole command line: generated malformed files and paths.

Every command that reads a file is handed a valid file with one defect drawn by hypothesis (a
bad cell, a ragged line, a blank line before it, bytes that are not UTF-8, an empty file, a
duplicated or missing column, a folder or a missing path instead of the file), and every command
that writes gets a bad output path (under a file, onto a user's file or folder). Each run must
exit with code 2 and one ``twinrig: error:`` line that names the file (and the line and the column
where the defect has one), print no traceback, and leave every path as it was: nothing outside
the output touched, no half-written file. The default runs draw 100 cases (~10 s); the slow ones 1000.
"""
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.helpers import CSV_COMMANDS, WRITERS, run_clean_failure

BAD_CELLS = ["abc", "", "nan", "inf", "-inf", "true", "1e400", "1..2", "--5"]




@st.composite
def defective_csv(draw):
    """(file name, bytes, argv template, [strings the error must name])."""
    name = draw(st.sampled_from(sorted(CSV_COMMANDS)))
    header, rows, argv = CSV_COMMANDS[name]
    columns = header.split(",")
    blank = draw(st.integers(0, 2))  # blank lines after the header: they must not shift line numbers
    defect = draw(st.sampled_from(["cell", "ragged", "binary", "empty", "duplicate", "missing", "folder", "absent"]))
    rows = list(rows)
    must = [name]
    if defect in ("cell", "ragged"):
        r = draw(st.integers(0, len(rows) - 1))
        line = 2 + blank + r
        if defect == "cell":
            c = draw(st.integers(0, len(columns) - 1))
            cells = rows[r].split(",")
            cells[c] = draw(st.sampled_from(BAD_CELLS))
            rows[r] = ",".join(cells)
            must += [f"{'row' if name in ('measured.csv', 'modal.csv') else 'line'} {line}", repr(columns[c])]
        else:
            rows[r] += ",7"
            must += [f"line {line}"]
    if defect == "duplicate":
        header += "," + draw(st.sampled_from(columns))
        rows = [row + ",1" for row in rows]
    if defect == "missing":
        drop = draw(st.integers(0, len(columns) - 1))
        header = ",".join(c for i, c in enumerate(columns) if i != drop)
        rows = [",".join(x for i, x in enumerate(row.split(",")) if i != drop) for row in rows]
        must += [columns[drop]]
    text = "\n".join([header] + [""] * blank + rows) + draw(st.sampled_from(["", "\n", "\r\n"]))
    data = text.encode()
    if defect == "binary":
        data = draw(st.binary(min_size=1, max_size=40)) + b"\xff\xfe" + data
    if defect == "empty":
        data = draw(st.sampled_from([b"", b"\n", b"  \n\n"]))
    return name, data, argv, defect, must


def _fuzz_csv(capsys, assets, case):
    name, data, argv, defect, must = case
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        target = work / name
        if defect == "folder":
            target.mkdir()
        elif defect != "absent":
            target.write_bytes(data)
        out = work / "out"
        args = [a.format(**{"in": target, "out": out, "gp": assets / "gp"}) for a in argv]
        run_clean_failure(capsys, args, work, *must)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=defective_csv())
def test_malformed_csv_files_fail_cleanly(capsys, assets, case):
    _fuzz_csv(capsys, assets, case)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=defective_csv())
def test_malformed_csv_files_fail_cleanly_many(capsys, assets, case):
    _fuzz_csv(capsys, assets, case)


@st.composite
def defective_raw(draw):
    """A raw rig test (CSV + JSON sidecar) with one defect; (file to name, mutate function)."""
    defect = draw(st.sampled_from(["cell", "sidecar-json", "sidecar-key", "sidecar-value", "lag", "binary"]))
    row = draw(st.integers(0, 2000))
    column = draw(st.sampled_from(["time_s", "force_x_N", "force_y_N", "disp_x_m", "disp_y_m"]))
    token = draw(st.sampled_from(BAD_CELLS))
    key = draw(st.sampled_from(["temperature_C", "force_N", "frequency_Hz", "sample_rate_Hz", "mass_kg"]))
    value = draw(st.sampled_from(['"hot"', "null", "true", "[1]", "1e400", '{}']))
    return defect, row, column, token, key, value


def _mutate_raw(folder: Path, case) -> list[str]:
    import json

    defect, row, column, token, key, value = case
    csv, sidecar = folder / "t.csv", folder / "t.json"
    if defect == "cell":
        lines = csv.read_text().split("\n")
        header = lines[0].split(",")
        cells = lines[row + 1].split(",")
        cells[header.index(column)] = token
        lines[row + 1] = ",".join(cells)
        csv.write_text("\n".join(lines))
        return ["t.csv", repr(column), f"line {row + 2}"]
    if defect == "binary":
        csv.write_bytes(b"\xff\xfe" + csv.read_bytes())
        return ["t.csv", "UTF-8"]
    meta = json.loads(sidecar.read_text())
    if defect == "sidecar-json":
        sidecar.write_text(json.dumps(meta)[:-3])
    elif defect == "sidecar-key":
        del meta[key]
        sidecar.write_text(json.dumps(meta))
    elif defect == "sidecar-value":
        text = json.dumps(meta).replace(f'"{key}": {json.dumps(meta[key])}', f'"{key}": {value}')
        sidecar.write_text(text)
    else:
        meta["phase_lag_rad"] = 100.0
        sidecar.write_text(json.dumps(meta))
    return ["t.json"] + ([key] if defect in ("sidecar-key", "sidecar-value") else [])


def _fuzz_raw(capsys, assets, case):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        shutil.copytree(assets / "raw", work / "raw")
        must = _mutate_raw(work / "raw", case)
        run_clean_failure(capsys, ["identify", work / "raw", "-o", work / "k.csv"], work, *must)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=defective_raw())
def test_malformed_raw_rig_files_fail_cleanly(capsys, assets, case):
    _fuzz_raw(capsys, assets, case)


@pytest.mark.slow
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=defective_raw())
def test_malformed_raw_rig_files_fail_cleanly_many(capsys, assets, case):
    _fuzz_raw(capsys, assets, case)


OUTPUT_CASES = dict(writer=st.sampled_from(WRITERS),
                    fault=st.sampled_from(["under-a-file", "users-file", "users-folder"]),
                    name=st.text(st.characters(codec="utf-8", categories=("L", "N")), min_size=1, max_size=8))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(**OUTPUT_CASES)
def test_bad_output_paths_fail_before_any_work(capsys, assets, writer, fault, name):
    _fuzz_output(capsys, assets, writer, fault, name)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(**OUTPUT_CASES)
def test_bad_output_paths_fail_before_any_work_many(capsys, assets, writer, fault, name):
    _fuzz_output(capsys, assets, writer, fault, name)


def _fuzz_output(capsys, assets, writer, fault, name):
    argv, kind = writer
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        blocker = work / f"{name}.x"
        blocker.write_text("a user's file")
        if fault == "under-a-file":
            output, must = blocker / "out", blocker
        elif fault == "users-file" or kind == "file":
            output, must = blocker, blocker  # a file where a file goes: no --overwrite; where a folder goes: a file
        else:
            output = work / name
            output.mkdir()
            (output / "notes.txt").write_text("mine")
            must = output
        args = [a.format(o=output, m=assets / "m.csv", c=assets / "c.csv", raw=assets / "raw", ds=assets / "ds.parquet",
                         gp=assets / "gp", p=assets / "p.csv") for a in argv]
        run_clean_failure(capsys, args, work, must)
