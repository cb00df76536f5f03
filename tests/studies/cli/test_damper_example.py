"""docs/examples/damper-test-article.toml end to end: a damper on a centring spring, no bearing, a light oil.
Config check, predict, a small dataset, a GP on it and Sobol indices through the GP."""
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from physics.support.model import SupportModel
from physics.support.sfd import coefficients
from studies.cli.main import main

EXAMPLE = Path(__file__).resolve().parents[3] / "docs" / "examples" / "damper-test-article.toml"


@pytest.fixture(autouse=True)
def _light_oil():
    with warnings.catch_warnings():  # ISO VG 2 lies below ASTM D341's 2 cSt: said once, expected here
        warnings.filterwarnings("ignore", message=".*ASTM D341")
        yield


def test_config_check_and_predict_the_damper_test_article(tmp_path, capsys):
    assert main(["config", "check", str(EXAMPLE)]) == 0
    out = capsys.readouterr().out
    assert "bearing: none" in out and "L/D = 0.2" in out and "[bearing]\n  type = 'none'" in out
    assert "bearing.Z" not in out  # the reference's ball geometry does not apply
    assert main(["predict", "support", "--config", str(EXAMPLE), "--temperature", "40", "--force", "600",
                 "--frequency", "100", "-o", str(tmp_path / "p.csv")]) == 0
    row = pd.read_csv(tmp_path / "p.csv").iloc[0]
    # no bearing: K = K_sc + K_film and C = C_film at the converged orbit and film temperature (closed form)
    model = SupportModel.from_toml(EXAMPLE)
    mu = model.lubricant.dynamic_viscosity(row.film_temperature_C)
    K_f, C_f = coefficients(mu, 2 * np.pi * 100.0, row.eccentricity_ratio, 0.0635, 0.0254, 0.251e-3, "pi")
    assert row.stiffness_N_per_m == pytest.approx(5.0e6 + K_f, rel=1e-12)
    assert row.damping_Ns_per_m == pytest.approx(C_f, rel=1e-12)
    reference = SupportModel.reference().evaluate(pd.DataFrame({"temperature_C": [40.0], "force_N": [600.0],
                                                                "frequency_Hz": [100.0]})).iloc[0]
    assert row.damping_Ns_per_m < 0.2 * reference.damping_Ns_per_m  # a thin oil in a wider gap damps far less


def test_a_small_dataset_a_gp_and_sobol_indices_of_the_damper_test_article(tmp_path):
    from surrogates import load
    from uq.datasets import load as load_dataset
    from uq.sobol import sobol_indices

    ds, gp = tmp_path / "ds.parquet", tmp_path / "gp"
    assert main(["dataset", "generate", "--config", str(EXAMPLE), "--n", "48", "-o", str(ds), "--no-progress"]) == 0
    dataset = load_dataset(ds)
    assert "bearing_gap_m" not in dataset.inputs.columns  # no bearing, no gap to sample
    assert dataset.inputs.force_N.between(100.0, 800.0).all()  # the article's own [ranges]
    assert main(["surrogate", "train", str(ds), "-o", str(gp), "--no-progress"]) == 0
    surrogate = load(gp, space=dataset.space)
    indices = sobol_indices(surrogate, dataset.space, n=512, seed=1, n_resamples=50).to_frame().set_index(
        ["output", "input"]).ST
    # on a centring spring of 5e6 N/m the film adds a few per cent: the spring decides K; the film's damping
    # goes with the clearance (c^-3), the orbit (force) and the oil's temperature, not with the spring
    assert indices["stiffness_N_per_m", "cage_stiffness_N_per_m"] > 0.8
    assert indices["damping_Ns_per_m", "clearance_m"] > 0.2
    assert indices["damping_Ns_per_m", "cage_stiffness_N_per_m"] < 0.1
