"""Designs: presets, files, TOML text, overrides, errors."""

import pickle

import pytest

import armlock


def test_presets_listed_and_loadable():
    names = armlock.presets()
    assert names[0] == "grace-fo" and "table2" in names
    for n in names:
        d = armlock.Design.preset(n)
        assert d.name == n
        assert d.tau_s > 0


def test_unknown_preset_is_a_value_error_naming_the_presets():
    with pytest.raises(ValueError) as e:
        armlock.Design.preset("nope")
    assert isinstance(e.value, armlock.InputError)
    assert "nope" in str(e.value) and "grace-fo" in str(e.value)


def test_toml_round_trip_and_file(tmp_path):
    d = armlock.Design.preset("grace-fo")
    back = armlock.Design.from_toml(d.to_toml())
    assert back == d and back.controller == d.controller
    p = tmp_path / "mine.toml"
    p.write_text(d.to_toml())
    assert armlock.Design.from_file(p) == d
    assert armlock.Design.load(str(p)).origin == str(p)


def test_bad_toml_names_the_key():
    text = armlock.Design.preset("grace-fo").to_toml().replace("ugf_hz = 35e3", "ugf_hz = -1.0")
    with pytest.raises(armlock.InputError, match="repeater"):
        armlock.Design.from_toml(text, origin="bad.toml")
    with pytest.raises(armlock.InputError, match="bad.toml"):
        armlock.Design.from_toml("name = ", origin="bad.toml")


def test_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        armlock.Design.from_file(tmp_path / "none.toml")


def test_set_returns_a_new_validated_design():
    d = armlock.Design.preset("grace-fo")
    e = d.set("link.tau_s", 0.0036)
    assert e.tau_s == 0.0036 and d.tau_s == 0.0018
    g = d.set("stages.G0.k", 6)
    # The controller scales with the stage gain: twice G0 doubles |G| everywhere.
    ad = armlock.analyze(d, [1.0, 10.0], doppler=False)
    ag = armlock.analyze(g, [1.0, 10.0], doppler=False)
    assert abs(ag.G / ad.G - 2.0).max() < 1e-12


def test_set_rejects_unknown_keys_and_bad_values():
    d = armlock.Design.preset("grace-fo")
    with pytest.raises(armlock.InputError, match="tau_x"):
        d.set("link.tau_x", 1.0)
    with pytest.raises(armlock.InputError):
        d.set("link.tau_s", -1.0)
    with pytest.raises(armlock.InputError):
        d.set("link..tau_s", 1.0)
    with pytest.raises(armlock.InputError):
        d.set("link.tau_s", object())


def test_pickle():
    d = armlock.Design.preset("table2")
    assert pickle.loads(pickle.dumps(d)) == d
