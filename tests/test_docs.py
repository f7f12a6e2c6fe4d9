"""The reference pages' parameter tables are generated from the declarations."""

import re
from pathlib import Path

import pytest

import plants
from turboctl.commands.params import markdown_table

DOCS = Path(__file__).resolve().parent.parent / "docs" / "plants"


def tables_in_docs():
    found = []
    for page in sorted(DOCS.glob("*.md")):
        for name, body in re.findall(r"<!-- params:(\w+) -->\n(.*?)<!-- /params -->",
                                     page.read_text(), flags=re.S):
            found.append((page.name, name, body))
    return found


@pytest.mark.parametrize("page,plant,body", tables_in_docs())
def test_parameter_table_matches_the_declaration(page, plant, body):
    assert body == markdown_table(plants.default_parameters(plant).table()), (
        f"{page}: regenerate with `turboctl params --plant {plant} --markdown`")


def test_every_plant_has_a_reference_page():
    text = " ".join(p.read_text() for p in DOCS.glob("*.md"))
    for name in plants.available():
        assert f'plants.load("{name}")' in text, name
