"""Units at the edges: parsing typed values and value lists."""

import pytest

from plants.units import parse_quantity, parse_typed_value, parse_value_list
from turboctl.cli import main


def test_typed_values_need_a_unit_unless_the_natural_one_is_si():
    assert parse_typed_value("15 bar", "Pa", "bar") == pytest.approx(15e5)
    assert parse_typed_value("0.3", "A", "A") == pytest.approx(0.3)
    with pytest.raises(ValueError, match="give a unit, e.g. '15 bar'"):
        parse_typed_value("15", "Pa", "bar")
    with pytest.raises(ValueError, match="dimension"):
        parse_typed_value("15 m", "Pa", "bar")
    assert parse_quantity("44500 rpm", "rad/s") == pytest.approx(4660.029, rel=1e-6)


def test_value_lists():
    conv = float
    assert parse_value_list("0:1:3", conv) == [0.0, 0.5, 1.0]
    assert parse_value_list("2:5:1", conv) == [2.0]
    assert parse_value_list("1;2;4", conv) == [1.0, 2.0, 4.0]
    for bad, match in (("0:1", "start:stop:count"), ("0:1:x", "not an integer"),
                       ("0:1:0", ">= 1"), (";", "no values")):
        with pytest.raises(ValueError, match=match):
            parse_value_list(bad, conv)


def test_set_on_a_coupled_plant_addresses_part_dot_name(capsys):
    assert main(["params", "--plant", "turboshaft", "--set", "igv.supply_pressure=15 bar"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines()
               if line.startswith("igv.supply_pressure "))
    assert row.split()[1:3] == ["15", "bar"]
    assert main(["params", "--plant", "turboshaft", "--set", "igv.supply_pressure=15"]) == 2
    assert "give a unit" in capsys.readouterr().err
