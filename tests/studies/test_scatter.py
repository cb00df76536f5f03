import numpy as np
import pandas as pd

from studies.cli.main import main
from studies.scatter import ellipse


def test_ellipse_holds_95_percent_of_a_normal_cloud():
    rng = np.random.default_rng(0)
    values = rng.multivariate_normal([1.0, 2.0], [[4.0, 1.5], [1.5, 1.0]], size=20000)
    e = ellipse(values)
    # the ellipse is the chi2(2) 95 % contour: its area is pi r^2 sqrt(det cov) with r^2 = 5.99
    x, y = e[:, 0], e[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))
    np.testing.assert_allclose(area, np.pi * 5.991 * np.sqrt(4.0 - 1.5**2), rtol=0.03)  # sampled cov: 1.5 %


def test_scatter_study_on_a_small_budget(tmp_path, capsys):
    assert main(["study", "scatter", "-o", str(tmp_path), "--n-chain", "6", "--n-train", "6",
                 "--n-surrogate", "500"]) == 0
    comparison = pd.read_csv(tmp_path / "comparison.csv")
    assert len(comparison) == 14  # seven seed conditions, K and C
    # on the same inputs the GP of 42 clean runs reproduces the chain's std (measured within 1 %)
    np.testing.assert_allclose(comparison.same_samples_std_ratio, 1.0, atol=0.05)
    repeats = pd.read_csv(tmp_path / "repeats.csv")
    assert set(repeats.method) == {"whole-chain", "surrogate"} and (repeats.group_size == 5).all()
    assert {"scatter_clouds.png", "convergence.png"} <= {p.name for p in tmp_path.glob("*.png")}
    assert "dominant input" in capsys.readouterr().out


def test_scatter_study_refuses_a_tiny_sample(tmp_path, capsys):
    assert main(["study", "scatter", "-o", str(tmp_path), "--n-chain", "2"]) == 2
    assert "--n-chain = 2" in capsys.readouterr().err
