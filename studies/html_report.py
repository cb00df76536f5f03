"""One self-contained HTML page per run: ``report.html`` beside the run's files.

Every study's ``run()`` ends with :func:`write`, and so does a diagnosis report. The page shows,
in this order: the headline (the verdict of the run, in a box coloured by ``status``), the
warnings, the figures of the folder (embedded as base64 PNG, so the page opens offline and can
be mailed alone), the tables (CSV files of the folder, the first rows of long ones; the run's
``summary.json`` as name/value pairs; a Markdown summary rendered as HTML), and last the run
block: the command line, the settings, the input files with their SHA-256, the seed, the code
version, the configuration and the time. Every value is written by its meaning
(:mod:`studies.report_format`): no ``nan``, ``[]`` or 17-digit floats. A study that hid something in
its data states it (``truth``) under the headline. The page loads nothing from the network: no
script, no font, no style sheet outside it.

A ``report.json`` beside it keeps the title, headline, status, truth and the run block, so that
:func:`write_index` (``twinrig report DIR...``) can join several runs into one index page.

>>> import tempfile
>>> out = tempfile.mkdtemp()
>>> page = write(out, "Sobol indices of the support", "the force drives the stiffness (ST = 0.55)",
...              run=RunBlock(inputs={"n": 8192}, seed=0))
>>> page.name, "ST = 0.55" in page.read_text(), json.loads((page.parent / METADATA).read_text())["inputs"]
('report.html', True, {'n': 8192})
>>> import shutil; shutil.rmtree(out)
"""
from __future__ import annotations

import base64
import contextlib
import datetime
import hashlib
import html
import json
import os
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from physics.numerics.checks import InputError
from physics.numerics.files import atomic_write, user_path
from studies.report_format import cell, header, markdown_html
from surrogates.provenance import code_version, jsonable

REPORT = "report.html"
METADATA = "report.json"
MAX_ROWS = 25  # rows of a table shown; the whole table stays in its CSV
MAX_COLUMNS = 24
STATUSES = ("ok", "warning", "failed", "info")
_COMMAND: list[str] = []  # the CLI's command line while it runs (:func:`invoked_as`)

STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 1.5em auto;
       max-width: 1200px; padding: 0 1em; color: #1b1b1b; line-height: 1.4; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.15em; margin-top: 1.6em;
     border-bottom: 1px solid #ccc; }
td .headline { font-size: 1em; margin: 0; }
.headline { font-size: 1.15em; padding: 0.7em 1em; border-left: 6px solid #888; background: #f4f4f4; }
.headline.ok { border-color: #2a7d2a; background: #eef7ee; }
.headline.warning { border-color: #c48a00; background: #fdf6e3; }
.headline.failed { border-color: #b22222; background: #fbeaea; }
.warnings li { color: #8a5a00; }
.truth { padding: 0.5em 1em; border-left: 6px solid #4a5fa8; background: #eef1fa; }
.markdown table { font-size: 0.85em; } .markdown td, .markdown th { text-align: left; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
.scroll { overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.4em 0 1em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; }
th { background: #eee; } td.text, th.text { text-align: left; }
caption { text-align: left; font-weight: bold; padding: 0.3em 0; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; white-space: pre-wrap; }
.meta td { text-align: left; }
img.thumb { max-width: 320px; height: auto; border: 1px solid #ddd; }
"""


@dataclass(frozen=True)
class Contents:
    """What a page shows from its folder, between the headline and the run block.

    Attributes
    ----------
    figures : file names of the PNGs to show, in order (default: every ``*.png`` of the folder)
    tables : file names of the CSV files to show (default: every ``*.csv`` of the folder); the
        other CSV files are listed with links
    frames : tables held in memory (caption -> DataFrame), shown first
    text_files : Markdown files of the folder rendered as HTML where present
    summary : a JSON file of the folder shown as name/value pairs where present (None: none)
    """

    figures: tuple | list | None = None
    tables: tuple | list | None = None
    frames: dict | None = None
    text_files: tuple | list = ("summary.md", "README.md")
    summary: str | None = "summary.json"


@dataclass(frozen=True)
class RunBlock:
    """The run block at the foot of the page (and in ``report.json``): what the run was given.

    Attributes
    ----------
    inputs : the run's settings (name -> value)
    seed : the random seed the run used (0 where the default seed 0 was used); a string says why
        there is none (``"none: deterministic"``); None is refused
    files : the input files the run read (paths): listed with their SHA-256
    configuration : the model's :class:`physics.numerics.configuration.Configuration`, or None for the
        reference configuration
    """

    inputs: dict | None = None
    seed: object = 0
    files: tuple | list = ()
    configuration: object = None

    def __post_init__(self):
        if self.seed is None:
            raise ValueError("seed = None: give the seed the run used (0 for the default) or a string saying why "
                             "there is none")


def write(folder, title: str, headline: str, *, status: str = "info", warnings=(), truth: str | None = None,
          contents: Contents = Contents(), run: RunBlock = RunBlock()) -> Path:
    """Write ``report.html`` (and ``report.json``) into ``folder``; return the page's path.

    Parameters
    ----------
    folder : path of the run's output folder (it must exist)
    title, headline : the page's title and its first sentence (the verdict of the run)
    status : ``"ok"``, ``"warning"``, ``"failed"`` or ``"info"``: the colour of the headline
    warnings : sentences shown under the headline
    truth : what a study hid in its data (its hidden truth), shown under the headline
    contents : the figures, tables and texts shown (:class:`Contents`; default: the folder's)
    run : the settings, seed, input files and configuration of the run block (:class:`RunBlock`)
    """
    out = Path(folder)
    if not out.is_dir():
        raise ValueError(f"report folder {out}: no such folder")
    if status not in STATUSES:
        raise ValueError(f"status = {status!r}; choose one of {STATUSES}")
    figures = sorted(p.name for p in out.glob("*.png")) if contents.figures is None else list(contents.figures)
    every_csv = sorted(p.name for p in out.glob("*.csv"))
    tables = every_csv if contents.tables is None else list(contents.tables)
    meta = jsonable({"title": title, "headline": headline, "status": status, "warnings": list(warnings),
                     "truth": truth, "command": command_line(), "inputs": dict(run.inputs or {}),
                     "input_files": {str(f): file_hash(f) for f in run.files}, "seed": run.seed,
                     "configuration": configuration_record(run.configuration), "version": code_version(),
                     "created": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
                     "figures": figures})
    body = [f"<h1>{_e(title)}</h1>", f'<p class="headline {status}">{_e(headline)}</p>']
    if truth:
        body.append(f'<p class="truth"><b>Hidden truth:</b> {_e(truth)}</p>')
    if meta["warnings"]:
        body.append('<ul class="warnings">' + "".join(f"<li>{_e(w)}</li>" for w in meta["warnings"]) + "</ul>")
    if figures:
        body.append("<h2>Figures</h2>")
        body += [_figure(out / name) for name in figures]
    frames = (contents.frames or {}).items()
    sections = [_frame_html(frame.iloc[:MAX_ROWS, :MAX_COLUMNS], caption) for caption, frame in frames]
    sections += [_text(out / name) for name in contents.text_files if (out / name).is_file()]
    if contents.summary and (out / contents.summary).is_file():
        sections.append(_summary_table(out / contents.summary))
    sections += [_csv_table(out / name) for name in tables]
    others = [name for name in every_csv if name not in tables]
    if others:
        sections.append("<p>Also in the folder: " + ", ".join(f'<a href="{_e(n)}">{_e(n)}</a>' for n in others)
                        + ".</p>")
    if sections:
        body.append("<h2>Tables</h2>")
        body += sections
    body.append("<h2>Run</h2>")
    body.append(_run_table(meta))
    page = _page(title, "\n".join(body))
    atomic_write(out / METADATA, json.dumps(meta, indent=2) + "\n")
    return atomic_write(out / REPORT, page)


def command_line() -> str:
    """The command that made the run: the ``twinrig`` command (set by the CLI), else the Python process's own."""
    return _COMMAND[-1] if _COMMAND else "python " + shlex.join(sys.argv)


@contextlib.contextmanager
def invoked_as(argv):
    """Within this block, reports state ``twinrig ARGV...`` as their command line (the CLI sets it)."""
    _COMMAND.append(shlex.join(["twinrig", *map(str, argv)]))
    try:
        yield
    finally:
        _COMMAND.pop()


def file_hash(path) -> dict:
    """``{"path": absolute path, "sha256": hex digest}`` of an input file."""
    path = Path(path)
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return {"path": str(path.resolve()), "sha256": digest.hexdigest()}


def configuration_record(configuration) -> dict:
    """The run block's configuration: source, sha256, text and keys taken from the reference (or the reference)."""
    if configuration is None:
        return {"source": "reference configuration", "sha256": None, "from_reference": []}
    return configuration.to_dict()


def write_index(folders, output) -> Path:
    """One index page at ``output`` (a file) that joins the reports of ``folders``: per run its
    title, headline (and hidden truth), seed and time, its first figure embedded, and a link to its page."""
    output = Path(output)
    rows = []
    for folder in map(Path, folders):
        meta = _read_report(folder)
        link = Path(os.path.relpath((folder / REPORT).resolve(), output.resolve().parent)).as_posix()
        first = next((folder / f for f in meta.get("figures", []) if (folder / f).is_file()), None)
        thumb = f'<img class="thumb" alt="{_e(first.name)}" src="{_png_uri(first)}">' if first else ""
        truth = f"<br><small>hidden truth: {_e(meta['truth'])}</small>" if meta.get("truth") else ""
        rows.append(f'<tr><td class="text"><a href="{_e(link)}">{_e(meta["title"])}</a><br>'
                    f"<small>{_e(str(folder))}</small></td>"
                    f'<td class="text"><div class="headline {_e(meta.get("status", "info"))}">'
                    f'{_e(meta["headline"])}</div>{truth}</td><td>{_e(_seed_text(meta.get("seed")))}</td>'
                    f'<td class="text">{_e(meta.get("created", ""))}</td><td>{thumb}</td></tr>')
    if not rows:
        raise InputError("twinrig report: give at least one run folder")
    table = ('<div class="scroll"><table><caption>runs</caption><tr><th class="text">run</th>'
             '<th class="text">headline</th><th>seed</th><th class="text">created</th><th>first figure</th></tr>'
             + "".join(rows) + "</table></div>")
    output.parent.mkdir(parents=True, exist_ok=True)
    title = f"twinrig: {len(rows)} run{'s' if len(rows) > 1 else ''}"
    return atomic_write(output, _page(title, f"<h1>{_e(title)}</h1>\n{table}"))


def records(named: dict) -> dict:
    """Tables from lists of dicts (caption -> list of dict) for :func:`write`'s ``frames``: nested values
    stay as they are and are written by their meaning (:func:`studies.report_format.cell`), e.g.
    ``records({"error ladder": d.to_dict()["ladder"]})``."""
    return {caption: pd.DataFrame([dict(row) for row in rows]) for caption, rows in named.items() if rows}


# -- pieces of a page -------------------------------------------------------------------------------
def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _page(title: str, body: str) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            # a data: favicon: the browser asks for /favicon.ico otherwise (a failed request offline)
            '<link rel="icon" href="data:,">'
            f"<title>{_e(title)}</title><style>{STYLE}</style></head>\n<body>\n{body}\n</body></html>\n")


def _png_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _figure(path: Path) -> str:
    if not path.is_file():
        raise InputError(f"report: figure {path} does not exist")
    return (f'<figure><img alt="{_e(path.stem)}" src="{_png_uri(path)}">'
            f"<figcaption>{_e(path.name)}</figcaption></figure>")


def _frame_html(frame: pd.DataFrame, caption: str) -> str:
    """A table with readable headers and every value written by its meaning; columns with no value dropped."""
    keep = [c for c in frame.columns if any(cell(v, str(c)) for v in frame[c])]
    frame = frame[keep]
    head = "".join(f'<th class="{_kind(frame[c])}">{_e(header(str(c)))}</th>' for c in frame.columns)
    rows = "".join("<tr>" + "".join(f'<td class="{_kind(frame[c])}">{_e(cell(v, str(c)))}</td>'
                                    for c, v in zip(frame.columns, row)) + "</tr>"
                   for row in frame.itertuples(index=False))
    return (f'<div class="scroll"><table><caption>{_e(caption)}</caption><tr>{head}</tr>{rows}</table></div>')


def _kind(column: pd.Series) -> str:
    return "num" if pd.api.types.is_numeric_dtype(column) and not pd.api.types.is_bool_dtype(column) else "text"


def _csv_table(path: Path) -> str:
    frame = pd.read_csv(path)
    n, m = frame.shape
    caption = path.name
    if n > MAX_ROWS or m > MAX_COLUMNS:
        caption += f" (first {min(n, MAX_ROWS)} of {n} rows, {min(m, MAX_COLUMNS)} of {m} columns; all in the file)"
    return _frame_html(frame.iloc[:MAX_ROWS, :MAX_COLUMNS], caption)


def _flatten(value, prefix: str = "") -> list[tuple[str, str]]:
    if isinstance(value, dict) and value:
        return [item for k, v in value.items() for item in _flatten(v, f"{prefix}{k}." if prefix or k else k)]
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        return [item for i, v in enumerate(value) for item in _flatten(v, f"{prefix}{i}.")]
    name = prefix.rstrip(".")
    text = cell(value, name.rsplit(".", 1)[-1])
    return [(name, text if len(text) <= 200 else text[:197] + "...")] if text else []


def _read_report(folder: Path) -> dict:
    """The ``report.json`` of a run folder, refused (:class:`InputError` naming it) where it is missing,
    not JSON or lacks the title and headline the index shows."""
    meta_path = folder / METADATA
    if not meta_path.is_file():
        raise InputError(f"{folder}: no {METADATA} (run a study or `twinrig diagnose -o DIR` into it first)")
    try:
        with user_path(meta_path):
            meta = json.loads(meta_path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"{meta_path}: not valid JSON ({error}); run the study into a new folder") from error
    if not isinstance(meta, dict) or not all(isinstance(meta.get(k), str) for k in ("title", "headline")):
        raise InputError(f"{meta_path}: not a twinrig report (no title and headline); run the study into a new folder")
    return meta


def _summary_table(path: Path) -> str:
    data = json.loads(path.read_text(encoding="utf-8"))
    if isinstance(data, dict):  # the configuration is the run block's (source, hash), not a table's
        data = {k: v for k, v in data.items() if k != "configuration"}
    pairs = _flatten(data)
    frame = pd.DataFrame(pairs[: 4 * MAX_ROWS], columns=["name", "value"])
    shown = "" if len(pairs) <= 4 * MAX_ROWS else f" (first {4 * MAX_ROWS} of {len(pairs)} entries)"
    return _frame_html(frame, path.name + shown)


def _text(path: Path) -> str:
    return f'<section class="markdown"><h3>{_e(path.name)}</h3>{markdown_html(path.read_text(encoding="utf-8"))}' \
           "</section>"


def _seed_text(seed) -> str:
    return "not stated" if seed is None else str(seed)


def _run_table(meta: dict) -> str:
    conf = meta["configuration"]
    rows = [("command", meta["command"]), ("seed", _seed_text(meta["seed"])), ("version", meta["version"]),
            ("created", meta["created"])]
    if conf.get("sha256"):
        taken = conf.get("from_reference") or []
        rows += [("configuration", f"{conf['source']} (SHA-256 {conf['sha256']})"),
                 ("keys from the reference", ", ".join(taken) if taken else "none: the file sets every key")]
    else:
        rows.append(("configuration", "reference configuration"))
    files = meta["input_files"]
    rows += [(f"input file: {Path(name).name}", f"{f['path']} (SHA-256 {f['sha256']})") for name, f in files.items()]
    rows += [(f"input: {k}", cell(v, k) or "none") for k, v in meta["inputs"].items()]
    if not files and not meta["inputs"]:
        rows.append(("inputs", "no input file; every setting at its default"))
    return ('<table class="meta"><caption>command, inputs, seed, version and configuration</caption>'
            + "".join(f"<tr><th>{_e(k)}</th><td>{_e(v)}</td></tr>" for k, v in rows) + "</table>")
