"""Fixtures the command-line fuzz harnesses share."""
import pytest

from studies.cli.main import main
from tests.studies.cli.reliability_data import raw_test, tiny_dataset
from tests.studies.cli.test_fuzz import CSV_COMMANDS


@pytest.fixture(scope="module")
def assets(tmp_path_factory):
    """Valid inputs kept outside the fuzzed folders: a dataset, a GP, a raw test, measurements, conditions."""
    folder = tmp_path_factory.mktemp("assets")
    tiny_dataset(folder / "ds.parquet")
    assert main(["surrogate", "train", str(folder / "ds.parquet"), "-o", str(folder / "gp")]) == 0
    raw_test(folder / "raw")
    header, rows, _ = CSV_COMMANDS["measured.csv"]
    (folder / "m.csv").write_text(header + "\n" + "\n".join(rows))
    (folder / "c.csv").write_text("temperature_C,force_N,frequency_Hz\n30,1200,40\n")
    (folder / "p.csv").write_text("temperature_C,force_N\n50,1200\n")
    return folder
