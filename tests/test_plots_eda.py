"""The exploratory figures' kernel density: scipy's gaussian_kde without importing scipy.stats."""

import numpy as np
import pytest
from scipy.stats import gaussian_kde

from wheelgp.plots.eda import density_figure, gaussian_kde_1d


@pytest.mark.parametrize("n", [2, 3, 50, 1000, 5000])
def test_the_density_is_scipys_gaussian_kde(n):
    rng = np.random.default_rng(n)
    for values in (rng.normal(size=n), 5 + 1e3 * rng.exponential(size=n), rng.integers(0, 3, n)):
        values = values.astype(float)
        if np.ptp(values) == 0:  # the figure draws a constant column as a line, not a density
            continue
        grid = np.linspace(values.min() - 1, values.max() + 1, 256)
        expected = gaussian_kde(values)(grid)
        np.testing.assert_allclose(gaussian_kde_1d(values, grid), expected, rtol=1e-9, atol=0)


def test_the_density_integrates_to_one_and_peaks_at_the_data():
    values = np.array([0.0, 0.0, 0.0, 10.0])
    grid = np.linspace(-20, 30, 20001)
    density = gaussian_kde_1d(values, grid)
    assert np.trapezoid(density, grid) == pytest.approx(1.0, abs=1e-6)
    assert abs(grid[np.argmax(density)]) < 0.5


def test_the_density_figure_draws_one_line_per_column_and_marks_a_constant_one():
    import pandas as pd

    rng = np.random.default_rng(0)
    table = pd.DataFrame({"force_x": rng.normal(size=300), "force_y": rng.normal(size=300)})
    table["force_z"] = 2.0
    fig = density_figure(table, ["force_x", "force_y", "force_z"], "t", 200, 0)
    (ax,) = [a for a in fig.axes if a.get_visible()]
    assert len(ax.get_lines()) == 3
    assert any("constant" in line.get_label() for line in ax.get_lines())
