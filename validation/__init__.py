"""turboctl stage: validation — checks on the nonlinear model.

Modules are imported on demand (``from validation.frequency_response import sinestream``);
this package imports none of them, so each stays independent.
"""
