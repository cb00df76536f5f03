"""Where the tests' data files are, whatever the test's folder and the working directory."""
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
REPOSITORY = DATA.parents[1]
