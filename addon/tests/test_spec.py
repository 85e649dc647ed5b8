import pytest

from vitrify import spec as specmod
from vitrify.spec import SpecError


def test_defaults_are_the_papers_first_element():
    s = specmod.default_spec()
    assert s["seed"] == 1
    assert s["element"]["size_um"] == 160.0
    g = s["grains"]
    assert (g["shape"], g["count"], g["size_um"], g["size_spread"], g["volume_fraction"]) == (
        "tetrahedron", 125, 46.0, 0.1, 0.40)
    p = s["packing"]
    assert (p["compact_toward"], p["rotations"], p["relax"]) == ("center", True, True)
    assert specmod.validate({}) == s


def test_partial_spec_fills_defaults_and_keeps_values():
    s = specmod.parse("seed = 7\n[grains]\ncount = 10\n[element]\nsize_um = [100, 120.5, 80]\n")
    assert s["seed"] == 7
    assert s["grains"]["count"] == 10
    assert s["grains"]["size_um"] == 46.0
    assert s["element"]["size_um"] == [100.0, 120.5, 80.0]


@pytest.mark.parametrize("text, key, fragment", [
    ("[grains]\nsise_um = 3\n", "grains.sise_um", "unknown key"),
    ("sed = 1\n", "sed", "unknown key"),
    ("[grains]\nsize_um = -3.0\n", "grains.size_um", "must be > 0"),
    ("[grains]\ncount = 12.5\n", "grains.count", "expected an integer"),
    ("[grains]\ncount = true\n", "grains.count", "expected an integer"),
    ("[grains]\ncount = \"125\"\n", "grains.count", "expected an integer"),
    ("[grains]\nshape = \"cube\"\n", "grains.shape", "one of tetrahedron"),
    ("[grains]\nvolume_fraction = 1.0\n", "grains.volume_fraction", "< 1"),
    ("[packing]\nrotations = 1\n", "packing.rotations", "true or false"),
    ("[element]\nsize_um = [1, 2]\n", "element.size_um", "[x, y, z]"),
    ("[element]\nsize_um = [1, -2, 3]\n", "element.size_um[1]", "must be > 0"),
    ("[grains.randomization]\ncorner_cut_depth = [0.5, 0.2]\n", "grains.randomization.corner_cut_depth",
     "min must not exceed max"),
    ("[grains.randomization]\nstretch = 0.9\n", "grains.randomization.stretch", "<= 0.5"),
    ("grains = 3\n", "grains", "expected a table"),
    ("[packing]\nmin_gap_um = 20.0\n", "packing.min_gap_um", "quarter of grains.size_um"),
    ("[packing]\nmin_gap_um = nan\n", "packing.min_gap_um", "must be"),
    ("[packing]\nmin_gap_um = 0.01\n", "packing.min_gap_um", "thousandth of grains.size_um"),
])
def test_invalid_values_name_the_key_and_what_is_allowed(text, key, fragment):
    with pytest.raises(SpecError) as err:
        specmod.parse(text)
    assert err.value.key == key
    assert str(err.value).startswith(key + ":")
    assert fragment in str(err.value)


def test_unknown_key_lists_allowed_keys():
    with pytest.raises(SpecError) as err:
        specmod.parse("[packing]\nrelaxx = true\n")
    assert "relax" in str(err.value) and "compact_toward" in str(err.value)


def test_bad_toml_and_missing_file(tmp_path):
    with pytest.raises(SpecError, match="not valid TOML"):
        specmod.parse("seed = = 1")
    with pytest.raises(SpecError, match="spec file .*nope.toml: no such file"):
        specmod.load(str(tmp_path / "nope.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text("[grains]\ncount = -1\n")
    with pytest.raises(SpecError, match=r"grains.count: .* \(in .*bad.toml\)"):
        specmod.load(str(bad))


def test_toml_round_trip_is_exact():
    s = specmod.parse("seed = 11\n[element]\nsize_um = [100.5, 90.0, 80.25]\n[grains]\nshape = \"mixed\"\n")
    text = specmod.to_toml(s)
    assert specmod.parse(text) == s
    assert "# Nominal grain size" in text  # documented keys
    assert specmod.parse(specmod.to_toml(s, comments=False)) == s


def test_every_field_has_documentation_and_a_valid_default():
    for key, f in specmod.fields():
        assert f.doc, key
    assert specmod.validate(specmod.default_spec()) == specmod.default_spec()


def test_spec_reference_in_docs_is_current():
    import importlib.util
    import os

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    path = os.path.join(root, "scripts", "spec_docs.py")
    mod_spec = importlib.util.spec_from_file_location("spec_docs", path)
    mod = importlib.util.module_from_spec(mod_spec)
    mod_spec.loader.exec_module(mod)
    with open(os.path.join(root, "docs", "spec.md"), encoding="utf-8") as fh:
        assert fh.read() == mod.render(), "docs/spec.md is stale: run scripts/spec_docs.py"


def test_readme_example_is_valid_and_the_default():
    """The README's spec example validates and states the built-in defaults."""
    import os
    import re
    import tomllib

    readme = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                          "README.md")
    with open(readme, encoding="utf-8") as fh:
        block = re.findall(r"```toml\n(.*?)```", fh.read(), re.S)[0]
    given = tomllib.loads(block)
    assert specmod.validate(given) == specmod.default_spec()

    def leaves(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from leaves(v, f"{prefix}{k}.")
            else:
                yield f"{prefix}{k}", v

    defaults = dict(leaves(specmod.default_spec()))
    for key, value in leaves(given):
        assert defaults[key] == value, key


def test_paths_with_control_characters_round_trip():
    """A path may hold a newline or another control character; what to_toml writes
    must read back as the same path (it did not: only \\ and " were escaped)."""
    s = specmod.default_spec()
    s["grains"]["ct"]["volume"] = 'a\nb\t\x01c"\\d'
    s = specmod.validate(s)
    assert specmod.parse(specmod.to_toml(s)) == s
