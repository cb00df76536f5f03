"""Sampled datasets: a model evaluated over a parameter space, in chunks, locally or on Dask.

:func:`generate` draws the whole design first (so the points do not depend on the chunking or
on where the chunks run), then evaluates it chunk by chunk. With a file given (``save``), every finished
chunk is kept in a sidecar folder ``<path>.chunks/`` (each written to a temporary name and
renamed), so an interrupted run started again recomputes only the missing chunks; the final
Parquet file is also written atomically and the sidecar removed once it is in place.

Two runs on one ``path`` at once: the second finds the first's lock file ``.<name>.lock``
(holding its process id) and stops with an error before it writes anything. A design
larger than the memory available (the points, the outputs and their copies) is refused up
front (:func:`require_memory`).
"""
from __future__ import annotations

import contextlib
import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from tqdm.auto import tqdm

from physics.numerics.checks import InputError, PathError
from physics.numerics.files import (
    INCOMPLETE,
    MARKER,
    OutputError,
    atomic_path,
    atomic_write,
    check_parent,
    file_hash,
    foreign_entries,
    read_marker,
    record,
)
from physics.numerics.locks import hold
from surrogates.provenance import code_version, frame_hash, jsonable
from uq.protocols import ModelCall, require_model
from uq.space import ParameterSpace

FORMAT_VERSION = 1
METADATA_KEY = b"twinrig"
# bytes a dataset point costs in memory per column (float64) times the copies made on the way
# (design, unit sample, chunk frames, concatenation, the Parquet table): six copies assumed, a safe side
BYTES_PER_VALUE = 8 * 6
COLUMNS_ASSUMED = 32  # outputs are not known before the model runs; the support model gives 15


@dataclass(frozen=True)
class Dataset:
    """Inputs and outputs of a sampled model, with their provenance.

    Attributes
    ----------
    inputs : DataFrame (n, d)
        The sampled points, one column per parameter of the space.
    outputs : DataFrame (n, k)
        The model's outputs at those points, same row order.
    metadata : dict
        ``space`` (``ParameterSpace.to_dict()``), ``model`` (name, class, config), ``n``,
        ``sampler``, ``seed``, ``chunk_size``, ``input_names``, ``output_names``,
        ``code_version``, ``format_version``.
    """

    inputs: pd.DataFrame
    outputs: pd.DataFrame
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.inputs) != len(self.outputs):
            raise InputError(f"inputs have {len(self.inputs)} rows but outputs {len(self.outputs)}")
        clash = sorted(set(self.inputs.columns) & set(self.outputs.columns))
        if clash:
            raise InputError(f"columns {clash} are both inputs and outputs; rename the model outputs")

    def __len__(self) -> int:
        return len(self.inputs)

    @property
    def space(self) -> ParameterSpace | None:
        """The parameter space the inputs were drawn from (None if the metadata has none)."""
        data = self.metadata.get("space")
        return ParameterSpace.from_dict(data) if data else None

    def to_frame(self) -> pd.DataFrame:
        """Inputs and outputs side by side."""
        return pd.concat([self.inputs, self.outputs], axis=1)

    def hash(self) -> str:
        """SHA-256 of the inputs and outputs (names and values)."""
        return frame_hash(self.inputs, self.outputs)

    def save(self, path: str | Path) -> Path:
        """Write a Parquet file with the metadata in the schema (temporary name, then rename)."""
        path = Path(path)
        meta = dict(self.metadata)
        meta.update(
            input_names=list(map(str, self.inputs.columns)),
            output_names=list(map(str, self.outputs.columns)),
            format_version=FORMAT_VERSION,
        )
        table = pa.Table.from_pandas(self.to_frame().reset_index(drop=True), preserve_index=False)
        schema_metadata = {**(table.schema.metadata or {}), METADATA_KEY: json.dumps(jsonable(meta))}
        table = table.replace_schema_metadata(schema_metadata)
        buffer = io.BytesIO()
        pq.write_table(table, buffer)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, buffer.getvalue())
        return path

    @classmethod
    def load(cls, path: str | Path) -> Dataset:
        """Read a dataset written by :meth:`save`."""
        path = Path(path)
        if not path.exists():
            raise PathError(path, "no such dataset file")
        if path.is_dir():
            raise InputError(f"{path} is a folder; give a dataset file (Parquet)")
        try:
            table = pq.read_table(path)
        except (pa.ArrowException, OSError) as error:
            raise InputError(f"{path} is not a readable Parquet dataset ({error})") from error
        raw = (table.schema.metadata or {}).get(METADATA_KEY)
        if raw is None:
            raise InputError(f"{path} is not a twinrig dataset (no {METADATA_KEY.decode()!r} metadata in the schema)")
        try:
            meta = json.loads(raw)
        except (ValueError, UnicodeDecodeError) as error:
            raise InputError(f"{path}: its twinrig metadata is not valid JSON ({error})") from error
        if not isinstance(meta, dict):
            raise InputError(f"{path}: its twinrig metadata is not a JSON object")
        if meta.get("format_version") != FORMAT_VERSION:
            raise InputError(
                f"{path} has dataset format version {meta.get('format_version')!r}; this twinrig reads {FORMAT_VERSION}"
            )
        frame = table.to_pandas()
        names = [*meta.get("input_names", []), *meta.get("output_names", [])]
        missing = [c for c in names if c not in frame.columns]
        if missing or not names:
            raise InputError(f"{path}: the columns {missing or 'input_names/output_names'} its metadata names are "
                             "missing; the file is damaged")
        return cls(frame[meta["input_names"]], frame[meta["output_names"]], meta)


@dataclass(frozen=True, kw_only=True)
class DatasetFile:
    """Where :func:`generate` writes a dataset.

    Attributes
    ----------
    path : str or Path
        The Parquet file; finished chunks are kept in ``<path>.chunks/`` until it is in place.
    overwrite : bool
        Replace a file already at ``path`` (the command line passes its ``--overwrite``).
    """

    path: str | Path
    overwrite: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.path, (str, os.PathLike)) or not str(self.path):
            raise InputError(f"path = {self.path!r} must be a file name (a non-empty str or Path)")
        if not isinstance(self.overwrite, (bool, np.bool_)):
            raise InputError(f"overwrite = {self.overwrite!r} must be True or False")


def load(path: str | Path) -> Dataset:
    """Read a dataset (see :meth:`Dataset.load`)."""
    return Dataset.load(path)


def _chunk_outputs(call: ModelCall, frame: pd.DataFrame) -> pd.DataFrame:
    """Evaluate one chunk (the function shipped to Dask workers)."""
    return call(frame.reset_index(drop=True))


def generate(
    model,
    space: ParameterSpace,
    n: int,
    sampler: str = "sobol",
    seed: int = 0,
    scheduler=None,
    chunk_size: int = 1000,
    progress: bool = True,
    output_names: list[str] | None = None,
    *,
    save: DatasetFile | None = None,
) -> Dataset:
    """Sample ``space`` and evaluate ``model`` there.

    Parameters
    ----------
    model
        ``evaluate(DataFrame) -> DataFrame`` (e.g. ``physics.support.model.SupportModel``) or a
        callable ``f(X (n, d)) -> (n,) or (n, k)``.
    space : ParameterSpace
    n : int
        Number of points.
    sampler : {"sobol", "lhs", "random"}
    seed : int
        Seed of the design (:func:`physics.numerics.sampling.unit_sample`).
    scheduler : None, str or distributed.Client
        None evaluates in this process; a ``"tcp://host:port"`` address or a Client runs the
        chunks on that dask.distributed cluster. The results are the same.
    chunk_size : int
        Points per chunk (the unit of progress, of resuming and of Dask tasks).
    progress : bool
        Show a tqdm bar over the chunks.
    output_names : list of str, optional
        Names of a callable's outputs (default ``y`` or ``y0, y1, ...``).
    save : DatasetFile, optional
        The Parquet file to write and whether it may replace one; enables resuming from
        ``<path>.chunks/``. Default: the dataset stays in memory.

    Returns
    -------
    Dataset
    """
    path, overwrite = (None, True) if save is None else (save.path, save.overwrite)
    if not isinstance(space, ParameterSpace):
        raise InputError(f"space must be a ParameterSpace, got {type(space).__name__}")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise InputError(f"chunk_size = {chunk_size!r} must be a positive integer")
    require_model(model)
    if scheduler is not None and not isinstance(scheduler, str) and not hasattr(scheduler, "submit"):
        raise InputError(f"scheduler must be None, a 'tcp://...' address or a dask Client, got {scheduler!r}")
    if isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n > 0:  # the sampler checks n itself
        require_memory(int(n), space.dim + COLUMNS_ASSUMED)
    if path is None:
        return _generate(model, space, n, sampler, seed, scheduler, chunk_size, None, progress, output_names)
    path = check_parent(path)
    chunk_folder(path)  # a user's folder where the chunks go is refused before any work
    with _lock(path):
        if not overwrite and path.exists():
            raise OutputError(f"{path} exists (written meanwhile by another run?); give overwrite to replace it")
        return _generate(model, space, n, sampler, seed, scheduler, chunk_size, path, progress, output_names)


def evaluate(model, inputs: pd.DataFrame, scheduler=None, chunk_size: int = 1000,
             output_names: list[str] | None = None) -> pd.DataFrame:
    """The outputs of ``model`` at the given ``inputs`` (rows in order), chunk by chunk in this
    process or on a dask.distributed ``scheduler``, as :func:`generate` evaluates its design."""
    require_model(model)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise InputError(f"chunk_size = {chunk_size!r} must be a positive integer")
    call = ModelCall(model, tuple(output_names) if output_names else None)
    chunks = {i: inputs.iloc[start : start + chunk_size] for i, start in enumerate(range(0, len(inputs), chunk_size))}
    results: dict[int, pd.DataFrame] = {}
    if scheduler is None:
        for i, frame in chunks.items():
            results[i] = _chunk_outputs(call, frame)
    else:
        _run_on_dask(scheduler, call, chunks, results.__setitem__)
    return pd.concat([results[i] for i in range(len(chunks))], ignore_index=True)


def require_memory(n: int, columns: int) -> None:
    """Refuse a dataset of ``n`` points x ``columns`` that would not fit in the memory available now."""
    need = n * columns * BYTES_PER_VALUE
    try:
        have = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # no sysconf (Windows): no guard
        return
    if need > have:
        raise MemoryError(
            f"n = {n} points need about {need / 2**30:.3g} GiB in memory ({columns} columns, "
            f"{BYTES_PER_VALUE} bytes per value with the copies made), but {have / 2**30:.3g} GiB are free; "
            f"generate at most {max(have // (columns * BYTES_PER_VALUE), 1)} points per dataset"
        )


def output_lock(path: str | Path):
    """A context manager holding ``path``'s lock file for one run, as :func:`generate` does: another
    live run's lock is an :class:`OutputError` (for writers of a dataset other than generate)."""
    return _lock(check_parent(path))


def _lock(path: Path):
    return hold(path)


def _generate(model, space, n, sampler, seed, scheduler, chunk_size, path, progress, output_names) -> Dataset:
    call = ModelCall(model, tuple(output_names) if output_names else None)
    inputs = space.sample(n, sampler=sampler, seed=seed)
    starts = range(0, len(inputs), int(chunk_size))
    chunks = {i: inputs.iloc[start : start + chunk_size] for i, start in enumerate(starts)}
    metadata = {
        "space": space.to_dict(),
        "model": call.describe(),
        "n": int(n),
        "sampler": sampler,
        "seed": jsonable(seed),
        "chunk_size": int(chunk_size),
        "code_version": code_version(),
    }
    store = _ChunkStore(path, metadata) if path is not None else None
    try:
        return _evaluate_chunks(call, inputs, chunks, metadata, store, scheduler, progress)
    except BaseException:
        if store is not None and not store.has_chunks():  # nothing to resume from: no sidecar left
            store.clear()
        raise


def _evaluate_chunks(call, inputs, chunks, metadata, store, scheduler, progress) -> Dataset:
    results = store.finished(len(chunks)) if store else {}
    missing = [i for i in chunks if i not in results]
    with tqdm(total=len(chunks), initial=len(results), unit="chunk", desc="dataset", disable=not progress) as bar:

        def done(i: int, out: pd.DataFrame) -> None:
            results[i] = out
            if store:
                store.put(i, out)
            bar.update()

        if scheduler is None:
            for i in missing:
                done(i, _chunk_outputs(call, chunks[i]))
        else:
            _run_on_dask(scheduler, call, {i: chunks[i] for i in missing}, done)
    outputs = pd.concat([results[i] for i in range(len(chunks))], ignore_index=True)
    dataset = Dataset(inputs.reset_index(drop=True), outputs, metadata)
    if store:
        dataset.save(store.path)
        store.clear()
    return dataset


def _run_on_dask(scheduler, call: ModelCall, chunks: dict, done) -> None:
    """Run the chunks on a dask.distributed cluster, handing each result to ``done`` as it lands."""
    from distributed import Client, as_completed

    if not chunks:
        return
    if isinstance(scheduler, str):
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as error:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler!r}: {error}") from error
    else:
        client = scheduler
    try:
        remote_call = client.scatter(call, broadcast=True)
        futures = {client.submit(_chunk_outputs, remote_call, frame, pure=False): i for i, frame in chunks.items()}
        try:
            for future in as_completed(futures):
                done(futures[future], future.result())
        finally:
            client.cancel(list(futures))
    finally:
        if isinstance(scheduler, str):
            client.close()


def chunk_folder(path: Path) -> Path:
    """The sidecar folder of ``path``'s finished chunks, checked: absent, or one twinrig made whose every entry
    still has the hash its marker recorded (a user's folder, a link, a file there is an :class:`OutputError`)."""
    folder = path.with_name(path.name + ".chunks")
    if folder.is_symlink():
        raise OutputError(f"{folder} is a symbolic link; twinrig keeps the chunks of {path.name} in a folder of its "
                          "own there: move the link away or choose another output name")
    if folder.exists():
        if not folder.is_dir():
            raise OutputError(f"{folder} is a file; twinrig keeps the chunks of {path.name} in a folder of that name: "
                              "move it away or choose another output name")
        foreign = foreign_entries(folder)
        if foreign or read_marker(folder) is None:
            shown = ", ".join(foreign[:3]) or "it is empty"
            raise OutputError(f"{folder} is not a chunk folder twinrig wrote ({shown}); twinrig keeps the chunks of "
                              f"{path.name} there: move it away or choose another output name")
    return folder


class _ChunkStore:
    """Finished chunks of one run in ``<path>.chunks/``, guarded by a manifest of the run and twinrig's marker
    (each chunk recorded with its hash as it lands, so the folder is twinrig's whole and may be removed)."""

    def __init__(self, path: Path, metadata: dict) -> None:
        self.path = path
        self.folder = chunk_folder(path)
        self.manifest = jsonable({k: v for k, v in metadata.items() if k != "code_version"})
        manifest_file = self.folder / "manifest.json"
        if manifest_file.exists():
            stored = json.loads(manifest_file.read_text())
            if stored != self.manifest:
                differs = sorted(k for k in set(stored) | set(self.manifest) if stored.get(k) != self.manifest.get(k))
                raise InputError(
                    f"{self.folder} holds chunks of another run (it differs in {differs}); "
                    "delete that folder or choose another output path"
                )
        else:
            self.folder.mkdir(exist_ok=True)
            atomic_write(manifest_file, json.dumps(self.manifest, indent=1))
            record(self.folder, "dataset chunks", INCOMPLETE)

    def _file(self, i: int) -> Path:
        return self.folder / f"chunk-{i:06d}.parquet"

    def finished(self, count: int) -> dict[int, pd.DataFrame]:
        out = {}
        for i in range(count):
            if self._file(i).exists():
                out[i] = pd.read_parquet(self._file(i))
        return out

    def put(self, i: int, frame: pd.DataFrame) -> None:
        with atomic_path(self._file(i)) as tmp:
            frame.to_parquet(tmp, index=False)
        record(self.folder, "dataset chunks", INCOMPLETE)

    def has_chunks(self) -> bool:
        return any(self.folder.glob("chunk-*.parquet"))

    def clear(self) -> None:
        """Remove the files twinrig recorded (with their hashes unchanged), then the folder if it is empty."""
        data = read_marker(self.folder) or {"files": {}}
        for name, digest in data["files"].items():
            target = self.folder / name
            if target.is_file() and not target.is_symlink() and file_hash(target) == digest:
                target.unlink()
        (self.folder / MARKER).unlink(missing_ok=True)
        with contextlib.suppress(OSError):  # something twinrig did not write is left there, and the folder with it
            self.folder.rmdir()
