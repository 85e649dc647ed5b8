import pytest

from vitrify.spec import presets
from vitrify import spec


def test_presets_validate_and_the_first_is_the_default():
    # The paper's left element with the paper's packing and bond model; the default spec
    # is the same element with the default (Monte Carlo) packing and (solid) bond model.
    default = spec.default_spec()
    assert default["bond"]["model"] == "solid" and default["packing"]["method"] == "monte_carlo"
    assert presets.preset("paper_left") == dict(default, bond=dict(default["bond"], model="paper"),
                                                packing=dict(default["packing"], method="paper"))
    for name in ("paper_left", "paper_right", "paper_right_ct"):
        assert presets.preset(name)["bond"]["model"] == "paper"
        assert presets.preset(name)["packing"]["method"] == "paper"
    for name in presets.PRESETS:
        s = presets.preset(name)
        assert spec.validate(s) == s


def test_quick_preset_is_the_small_test_spec():
    from conftest import SMALL_SPEC

    assert presets.preset("quick") == spec.parse(SMALL_SPEC)


def test_unknown_preset_names_the_choices():
    with pytest.raises(KeyError, match="paper_left"):
        presets.preset("nope")
