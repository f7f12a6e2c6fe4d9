"""turboctl params --plant P: the parameter table (name, value, unit, provenance)."""

from __future__ import annotations

from plants.units import format_value

from ..common import add_range_option, dump_json, load_plant, print_table


def register(sub):
    p = sub.add_parser("params", help="list a plant's parameters with units and provenance",
                       description="List a plant's parameters: name, value in its display "
                       "unit, unit, provenance (seed / public / assumed / derived / "
                       "calibrated / user), and what it is.")
    p.add_argument("--plant", required=True, help="plant name (igv, pts, fcu, ...)")
    p.add_argument("--params", metavar="FILE",
                   help="TOML file of parameter overrides (default: the shipped set, "
                   "plants/data)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a parameter, e.g. --set 'supply_pressure=15 bar'")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    add_range_option(p)
    p.add_argument("--markdown", action="store_true",
                   help="print the Markdown table used in docs/plants/*.md")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    plant = load_plant(args.plant, args.set, args.params)
    rows = plant.params.table()
    if args.json:
        print(dump_json({"plant": plant.name, "parameters": rows}))
        return 0
    if args.markdown:
        print(markdown_table(rows), end="")
        return 0
    for r in rows:
        r["value"] = format_value(r["value"])
    print_table(rows, ["name", "value", "unit", "provenance", "description"])
    return 0


def markdown_table(rows: list[dict]) -> str:
    """The parameter table of a plant's reference page, generated from the declaration
    and the shipped file so that the documentation cannot drift from the code."""
    lines = ["| name | value | unit | range (SI) | provenance | description; source |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        source = f"; {r['source']}" if r["source"] else ""
        lines.append(f"| `{r['name']}` | {format_value(r['value'])} | {r['unit']} | "
                     f"{r['range']} | {r['provenance']} | {r['description']}{source} |")
    return "\n".join(lines) + "\n"
