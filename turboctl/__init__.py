"""turboctl: the command line and the report, the consumer of the four stages
(``plants -> linearize -> design -> validation -> turboctl``). No physics, no numerics."""

__version__ = "0.1.0"
