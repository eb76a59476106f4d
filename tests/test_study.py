"""Studies: overlays over the default study, and the folder each study writes to."""

import pytest
import yaml
from conftest import REPO

from wheelgp.config import ConfigError, load_config
from wheelgp.study import check_study, merge_overlay, merge_patch, study_config

BASE = REPO / "config" / "config.yaml"


def test_mappings_merge_null_removes_and_lists_replace():
    base = {"a": {"x": 1, "y": [1, 2]}, "b": 2, "c": {"d": 1}}
    patch = {"a": {"y": [3], "z": 0}, "b": None, "c": 5}
    assert merge_patch(base, patch) == {"a": {"x": 1, "y": [3], "z": 0}, "c": 5}
    assert base == {"a": {"x": 1, "y": [1, 2]}, "b": 2, "c": {"d": 1}}  # not modified


def test_datasets_are_replaced_as_a_whole_and_their_pairs_go_with_them():
    base = {
        "datasets": {"terra": {"simulate": {"fidelity": "terra"}}},
        "multifidelity": {"pairs": [{"low": "terra", "high": "scm"}], "seeds": 2},
    }
    mine = {"datasets": {"mine": {"table": {"path": "t.csv", "target": "y"}}}}
    merged = merge_overlay(base, mine)
    assert merged["datasets"] == mine["datasets"]
    assert merged["multifidelity"] == {"seeds": 2}
    own_pairs = {**mine, "multifidelity": {"pairs": [{"low": "a", "high": "b"}]}}
    assert merge_overlay(base, own_pairs)["multifidelity"]["pairs"] == [{"low": "a", "high": "b"}]
    # an overlay without datasets keeps the base's datasets and pairs
    assert merge_overlay(base, {"split": {"repeats": 2}})["multifidelity"] == base["multifidelity"]


def test_a_study_is_named_by_its_key_or_its_file(tmp_path):
    (tmp_path / "mine.yaml").write_text("split: {seed: 3}\n")
    (tmp_path / "named.yaml").write_text("study: other\n")
    assert study_config(BASE, [])["study"] == "default"
    assert study_config(BASE, [tmp_path / "mine.yaml"])["study"] == "mine"
    assert study_config(BASE, [tmp_path / "named.yaml"])["study"] == "other"
    assert study_config(BASE, [BASE])["study"] == "default"  # the default over itself
    both = study_config(BASE, [BASE, tmp_path / "mine.yaml"], {"split": {"seed": 4}})
    assert both["study"] == "mine" and both["split"]["seed"] == 4


def test_shipped_studies_share_the_default_method_block():
    default = load_config(BASE)
    thesis, repeated, smoke = (
        load_config(REPO / "config" / f"{n}.yaml") for n in ("thesis", "repeated", "smoke")
    )
    assert [s["study"] for s in (default, thesis, repeated, smoke)] == [
        "default",
        "thesis",
        "repeated",
        "smoke",
    ]
    assert len(default["search"]["methods"]) == 7
    assert thesis["search"]["methods"] == default["search"]["methods"]
    assert set(repeated["search"]["methods"]) == set(default["search"]["methods"]) - {
        "subset_bic",
        "forward_bic",
    }
    assert repeated["search"]["methods"]["halving"] == default["search"]["methods"]["halving"]
    assert list(smoke["search"]["methods"]) == ["greedy_bic"]
    assert thesis["datasets"]["scm"]["simulate"]["runs"] == 500
    assert repeated["datasets"] == default["datasets"] and repeated["split"]["repeats"] == 5
    # no shipped study file repeats the default's method block
    for name in ("thesis", "repeated", "smoke", "multifidelity"):
        text = (REPO / "config" / f"{name}.yaml").read_text()
        assert "RationalQuadratic" not in text, name


def test_bad_study_names_and_reserved_dataset_names_are_errors(tmp_path):
    with pytest.raises(ConfigError, match=r"config: study: 'a/b' must be a folder name"):
        check_study({"study": "a/b", "datasets": {}})
    with pytest.raises(ConfigError, match=r"config: datasets.tables: the name is taken"):
        check_study({"study": "s", "datasets": {"tables": {}}})
    path = tmp_path / "list.yaml"
    path.write_text(yaml.safe_dump([1, 2]))
    with pytest.raises(ConfigError, match=r"list.yaml: the file holds a list, not a mapping"):
        load_config(path)
