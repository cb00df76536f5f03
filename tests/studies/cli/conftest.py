"""Fixtures the command-line fuzz harnesses share."""
import pytest

from studies.cli.main import main
from tests.helpers import CSV_COMMANDS
from tests.studies.cli.reliability_data import raw_test, tiny_dataset


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny dataset (``ds.parquet``) and the GP trained on it by the CLI (``gp``), in one folder per module."""
    folder = tmp_path_factory.mktemp("trained")
    tiny_dataset(folder / "ds.parquet")
    assert main(["surrogate", "train", str(folder / "ds.parquet"), "-o", str(folder / "gp")]) == 0
    return folder


@pytest.fixture(scope="module")
def assets(trained):
    """Valid inputs kept outside the fuzzed folders: the dataset and GP of :func:`trained`, a raw test,
    measurements, conditions."""
    folder = trained
    raw_test(folder / "raw")
    header, rows, _ = CSV_COMMANDS["measured.csv"]
    (folder / "m.csv").write_text(header + "\n" + "\n".join(rows))
    (folder / "c.csv").write_text("temperature_C,force_N,frequency_Hz\n30,1200,40\n")
    (folder / "p.csv").write_text("temperature_C,force_N\n50,1200\n")
    return folder


@pytest.fixture
def conditions(tmp_path):
    """One rig condition as a conditions file."""
    path = tmp_path / "c.csv"
    path.write_text("temperature_C,force_N,frequency_Hz\n30,1200,40\n")
    return path
