import pytest

from vitrify.spec import presets
from vitrify import spec


def test_presets_validate_and_the_first_is_the_default():
    assert presets.preset("paper_left") == spec.default_spec()
    for name in presets.PRESETS:
        s = presets.preset(name)
        assert spec.validate(s) == s


def test_quick_preset_is_the_small_test_spec():
    from conftest import SMALL_SPEC

    assert presets.preset("quick") == spec.parse(SMALL_SPEC)


def test_unknown_preset_names_the_choices():
    with pytest.raises(KeyError, match="paper_left"):
        presets.preset("nope")
