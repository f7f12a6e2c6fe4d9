"""Parameter sets: units, ranges, provenance, error messages naming file and key."""

import pytest

import plants
from plants.ehsa import EhsaParameters
from plants.errors import ParameterError
from plants.parameters import PROVENANCES, data_path


@pytest.mark.parametrize("name", ["igv", "pts"])
def test_shipped_sets_load_with_provenance_for_every_value(name):
    params = plants.default_parameters(name)
    rows = params.table()
    assert len(rows) == len(EhsaParameters.names())
    for row in rows:
        assert row["provenance"] in PROVENANCES and row["provenance"] != "user", row["name"]


def test_units_are_converted_to_si():
    params = plants.default_parameters("igv")
    assert params.supply_pressure == pytest.approx(37e5)
    assert params.null_current == pytest.approx(0.3)
    assert params.piston_diameter == pytest.approx(0.032)
    assert params.vane_angle_mid == pytest.approx(15 * 3.141592653589793 / 180)


def write(tmp_path, text):
    path = tmp_path / "p.toml"
    path.write_text(text)
    return path


def test_unknown_key_names_file_and_key(tmp_path):
    path = write(tmp_path, 'supply_presure = "30 bar"\n')
    with pytest.raises(ParameterError, match=r"p\.toml.*'supply_presure'.*supply_pressure"):
        plants.load("igv", path)


def test_wrong_dimension_names_key(tmp_path):
    path = write(tmp_path, 'supply_pressure = "30 m"\n')
    with pytest.raises(ParameterError, match=r"'supply_pressure'.*dimension"):
        plants.load("igv", path)


@pytest.mark.parametrize("key,value,reason", [
    ("dead_volume_a", "-1 cm^3", "must be > 0"),
    ("piston_mass", "0 kg", "must be > 0"),
    ("discharge_coefficient", "1.2", "must be <= 1"),
    ("discharge_coefficient", "0", "must be > 0"),
    ("supply_pressure", "nan bar", "not a finite"),
])
def test_out_of_range_values_are_rejected(key, value, reason):
    with pytest.raises(ParameterError, match=rf"'{key}'.*{reason}"):
        plants.load("igv", {key: value})


def test_consistency_checks_name_the_keys():
    with pytest.raises(ParameterError, match="rod_diameter"):
        plants.load("igv", {"rod_diameter": "40 mm"})


def test_bad_provenance_and_bad_toml(tmp_path):
    path = write(tmp_path, 'piston_mass = { value = "2 kg", provenance = "guess" }\n')
    with pytest.raises(ParameterError, match="provenance 'guess'"):
        plants.load("igv", path)
    path = write(tmp_path, "piston_mass = = 2\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        plants.load("igv", path)
    with pytest.raises(ParameterError, match="no such parameter file"):
        plants.load("igv", tmp_path / "missing.toml")


def test_complete_file_requires_every_key(tmp_path):
    path = write(tmp_path, '[parameters]\npiston_mass = "2 kg"\n')
    with pytest.raises(ParameterError, match="missing parameter"):
        EhsaParameters.from_toml(path)


def test_overrides_keep_other_values_and_mark_provenance():
    base = plants.default_parameters("igv")
    changed = base.replace({"supply_pressure": "15 bar"})
    assert changed.supply_pressure == pytest.approx(15e5)
    assert changed.piston_mass == base.piston_mass
    assert changed.provenance["supply_pressure"][0] == "user"
    assert base.supply_pressure == pytest.approx(37e5)  # frozen original untouched
    with pytest.raises(AttributeError):
        base.supply_pressure = 1.0


def test_unknown_plant_lists_the_available_ones():
    with pytest.raises(plants.UnknownPlantError, match="available: .*igv"):
        plants.load("igvv")


def test_shipped_files_exist():
    assert data_path("igv.toml").is_file() and data_path("pts.toml").is_file()
