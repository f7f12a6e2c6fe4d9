"""The shipped plants. Each new plant adds one ``register`` call here."""

from .ehsa import EhsaParameters, build_ehsa
from .registry import register

register("igv", "inlet guide vane EHSA (seed sec. 5)", EhsaParameters, build_ehsa, "igv.toml")
register("pts", "power turbine stator EHSA (seed sec. 5)", EhsaParameters, build_ehsa,
         "pts.toml")
