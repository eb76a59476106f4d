"""Evaluation figures: one learning-curve panel per method, deterministic SVG."""

import pandas as pd
import pytest

from wheelgp.plots.common import save_figure
from wheelgp.plots.evaluation import calibration_figure, comparison_figure, learning_curve_figure


def curves():
    rows = [
        dict(method=m, size=s, seed=seed, r2=0.5 + s / 200 + 0.01 * seed, fraction_of_full=s / 100)
        for m in ("halving", "greedy_bic", "pc_compare", "compositional")
        for s in (20, 50, 100)
        for seed in range(3)
    ]
    return pd.DataFrame(rows)


def test_learning_curves_have_one_visible_panel_per_method_on_a_log_axis():
    fig = learning_curve_figure(curves(), "SCM")
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert sorted(ax.get_title() for ax in visible) == [
        "compositional",
        "greedy_bic",
        "halving",
        "pc_compare",
    ]
    assert all(ax.get_xscale() == "log" for ax in visible)


def test_sparse_points_continue_the_exact_curve_in_a_second_line_that_names_m():
    exact = curves().assign(model_kind="exact", inducing=pd.NA)
    sparse = pd.DataFrame(
        [
            dict(
                method=m,
                size=s,
                seed=0,
                r2=0.9,
                fraction_of_full=f,
                model_kind="sparse",
                inducing=256,
            )
            for m in ("halving", "greedy_bic", "pc_compare", "compositional")
            for s, f in ((2000, 0.95), (21140, 1.0))
        ]
    )
    fig = learning_curve_figure(pd.concat([exact, sparse], ignore_index=True), "TerRA")
    ax = next(ax for ax in fig.axes if ax.get_title() == "halving")
    exact_line, sparse_line = ax.get_lines()[:2]
    assert list(exact_line.get_xdata()) == [20, 50, 100]
    # the sparse line starts at the last exact point and runs to every training row
    assert list(sparse_line.get_xdata()) == [100, 2000, 21140]
    assert list(sparse_line.get_ydata())[1:] == [0.95, 1.0]
    assert "m = 256" in sparse_line.get_label()


def test_learning_curve_rejects_an_unknown_score():
    with pytest.raises(ValueError, match="score"):
        learning_curve_figure(curves(), "SCM", score="accuracy")


def test_learning_curve_svg_is_identical_across_reruns(tmp_path):
    for name in ("a", "b"):
        save_figure(
            learning_curve_figure(curves(), "SCM"),
            tmp_path / f"{name}.png",
            tmp_path / f"{name}.svg",
        )
    assert (tmp_path / "a.svg").read_bytes() == (tmp_path / "b.svg").read_bytes()
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_comparison_figure_draws_one_bar_per_entry():
    overall = pd.DataFrame(
        dict(
            dataset="scm",
            entry=["basic", "greedy_bic", "hgb"],
            kind=["basic", "final", "peer"],
            rmse=[2.0, 1.0, 1.5],
            nlpd=[2.0, 1.0, 1.8],
            meets_goal=[False, True, False],
        )
    )
    fig = comparison_figure(overall, "scm")
    rmse_axis = fig.axes[0]
    assert [t.get_text() for t in rmse_axis.get_xticklabels()] == ["basic", "greedy_bic", "hgb"]
    assert [p.get_height() for p in rmse_axis.patches] == [2.0, 1.0, 1.5]


def test_comparison_figure_draws_each_interval_as_an_error_bar():
    overall = pd.DataFrame(
        dict(
            dataset="scm",
            entry=["basic", "greedy_bic", "hgb"],
            kind=["basic", "final", "peer"],
            best_peer="hgb",
            rmse=[2.0, 1.0, 1.5],
            rmse_low=[1.5, 0.75, 1.0],
            rmse_high=[2.5, 1.5, 2.5],
            nlpd=[2.0, 1.0, 1.8],
            nlpd_low=[1.0, 0.5, 1.0],
            nlpd_high=[3.0, 1.5, 2.0],
            meets_goal=[False, True, False],
        )
    )
    rmse_axis = comparison_figure(overall, "scm").axes[0]
    (bars,) = [c for c in rmse_axis.containers if hasattr(c, "errorbar") and c.errorbar]
    segments = bars.errorbar.lines[2][0].get_segments()
    assert [(s[0][1], s[1][1]) for s in segments] == [(1.5, 2.5), (0.75, 1.5), (1.0, 2.5)]


def test_calibration_figure_has_one_line_per_model_in_its_panel():
    rows = [
        dict(
            dataset="scm",
            entry=e,
            kind=k,
            nominal=p,
            coverage=p * f,
            low=p * f - 0.05,
            high=min(p * f + 0.05, 1.0),
        )
        for e, k, f in (("basic", "basic", 1.0), ("greedy_bic", "final", 0.9), ("hgb", "peer", 0.8))
        for p in (0.5, 0.8, 0.9, 0.95, 0.99)
    ]
    fig = calibration_figure(pd.DataFrame(rows), "scm")
    gp_axis, peer_axis = fig.axes[:2]
    assert [t.get_text() for t in gp_axis.get_legend().get_texts()] == [
        "nominal",
        "basic",
        "greedy_bic",
    ]
    assert [t.get_text() for t in peer_axis.get_legend().get_texts()] == ["nominal", "hgb"]
    hgb_line = peer_axis.lines[1]
    assert list(hgb_line.get_ydata()) == pytest.approx([0.4, 0.64, 0.72, 0.76, 0.792])


def test_comparison_figure_names_a_missing_dataset():
    overall = pd.DataFrame(
        dict(
            dataset=["scm"],
            entry=["basic"],
            kind=["basic"],
            rmse=[1.0],
            nlpd=[1.0],
            meets_goal=[False],
        )
    )
    with pytest.raises(ValueError, match="terra"):
        comparison_figure(overall, "terra")
