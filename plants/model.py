"""The symbolic plant: declared once, everything else derived.

:class:`ModelBuilder` is the small declare-then-freeze API (in the manner of do-mpc's
``Model``): declare states, inputs and outputs with units, write their right-hand sides
from the element functions, then :meth:`ModelBuilder.build` freezes them into a
:class:`Plant`. A plant holds one CasADi graph ``f(x, u, p)``, ``h(x, u, p)``; simulation
(CVODES), ``nlsys()`` for python-control, trim and linearization all evaluate that graph,
so they cannot disagree.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import SignalError, SteadyStateError
from .limits import check_samples
from .parameters import CompositeParameters, ParameterSet
from .ranges import check_inputs, check_signal, check_state, collect
from .suggest import did_you_mean

__all__ = ["Signal", "DomainBound", "ModelBuilder", "Plant", "clip_number"]


@dataclass(frozen=True)
class Signal:
    """A named state, input or output.

    Attributes
    ----------
    name : str
        Identifier (python-control signal name; no '.').
    unit : str
        SI unit of the value.
    description : str
        What it is.
    display_unit : str
        Unit for tables, plots and the command line.
    scale : float
        Typical magnitude (SI). Used to scale the integrator's absolute tolerance and
        finite-difference steps, so pressures (~1e6 Pa) and positions (~1e-4 m) are
        treated alike.
    nominal : float
        Nominal value (inputs: the value used when none is given; states: the initial guess).
    low, high : float or None
        Physical range, where one exists (used as trim bounds).
    rated : float or None
        Rated value (SI) where the plant declares one: ``70 %`` on the command line is
        70 % of it (the engine's rated power, speeds and fuel flow at ISA sea level).
    """

    name: str
    unit: str
    description: str
    display_unit: str
    scale: float
    nominal: float = 0.0
    low: float | None = None
    high: float | None = None
    rated: float | None = None


@dataclass(frozen=True)
class DomainBound:
    """A condition of the physical domain: ``low <= signal <= high`` along every trajectory.

    ``plant.simulate`` stops with a :class:`~plants.errors.SimulationError` at the instant a
    trajectory leaves it (``docs/plants/*.md`` list each plant's bounds).

    Attributes
    ----------
    name : str
        A state or output of the plant.
    low, high : float or None
        Bounds in the signal's SI unit (None: unbounded on that side).
    reason : str
        Why values beyond the bound are not physical ("absolute temperature").
    """

    name: str
    low: float | None
    high: float | None
    reason: str

    def describe(self, unit: str = "") -> str:
        """The bound as text, e.g. ``'pt_speed >= 0 rad/s (a spool does not turn backwards)'``."""
        u = f" {unit}" if unit else ""
        parts = []
        if self.low is not None:
            parts.append(f"{self.name} >= {self.low:.6g}{u}")
        if self.high is not None:
            parts.append(f"{self.name} <= {self.high:.6g}{u}")
        return " and ".join(parts) + (f" ({self.reason})" if self.reason else "")


def _is_symbolic(value) -> bool:
    return isinstance(value, (ca.SX, ca.MX))


def _number(value):
    """A declaration's number: a float, or (building a template from traced parameters)
    the expression of ``p`` it is."""
    return value if _is_symbolic(value) else float(value)


def clip_number(value, low: float | None = None, high: float | None = None):
    """``min(max(value, low), high)`` of a declaration's number (a nominal guess, a
    range) that also holds when the number is an expression of ``p`` (a template build,
    :meth:`Plant.with_values`), where Python's ``min``/``max`` cannot compare."""
    if _is_symbolic(value):
        if low is not None:
            value = ca.fmax(value, low)
        return value if high is None else ca.fmin(value, high)
    if low is not None:
        value = max(value, low)
    return value if high is None else min(value, high)


def _check_name(name: str, taken: set[str]) -> None:
    if not name.isidentifier() or "." in name:
        raise SignalError(f"signal name {name!r} must be an identifier without '.'")
    if name in taken:
        raise SignalError(f"signal name {name!r} is declared twice")


class ModelBuilder:
    """Declare a plant symbolically, then :meth:`build` it.

    Parameters
    ----------
    name : str
        Plant name (``"igv"``, ``"fcu"``...).
    params : ParameterSet
        The numeric parameter set; ``builder.p`` is its symbolic twin, whose fields are
        CasADi symbols, so parameters stay arguments of the graph (``p`` in ``f(x, u, p)``).
    description : str
        One line for listings.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> from plants.parameters import ParameterSet, parameter
    >>> @dataclass(frozen=True, kw_only=True)
    ... class TankParameters(ParameterSet):
    ...     area: float = parameter("m**2", "tank cross-section", positive=True)
    >>> b = ModelBuilder("tank", TankParameters(area=2.0))
    >>> level = b.state("level", "m", "water level", scale=1.0, nominal=0.5)
    >>> inflow = b.input("inflow", "m**3/s", "inflow", nominal=1e-3, scale=1e-3)
    >>> b.set_rhs("level", (inflow - 1e-3 * level) / b.p.area)
    >>> b.output("level", "m", "water level", level)
    >>> plant = b.build()
    >>> plant.state_names, plant.input_names
    (['level'], ['inflow'])
    """

    def __init__(self, name: str, params: ParameterSet | CompositeParameters,
                 description: str = ""):
        self.name = name
        self.description = description
        self.params = params
        traced = getattr(params, "_traced_vector", None)
        if traced is not None:  # the template build: the parameters are the graph's symbols
            self.p, self._p_sym = params, traced
        elif isinstance(params, CompositeParameters):
            self.p, self._p_sym = params.symbolic()
        else:
            self.p, self._p_sym = type(params).symbolic()
        self.prefix = ""
        self._root = self
        self._states: list[tuple[Signal, ca.SX]] = []
        self._inputs: list[tuple[Signal, ca.SX]] = []
        self._outputs: list[tuple[Signal, ca.SX]] = []
        self._rhs: dict[str, ca.SX] = {}
        self._taken: dict[str, set[str]] = {"state": set(), "input": set(), "output": set()}
        self._hold: dict[str, float] = {}
        self._domain: list[DomainBound] = []

    def subsystem(self, part: str, prefix: str | None = None) -> ModelBuilder:
        """A view of this builder for one part of a coupled plant.

        Its ``p`` and ``params`` are those of the part ``part`` of this builder's
        :class:`~plants.parameters.CompositeParameters`; every state, input and output it
        declares is named ``<prefix>_<name>`` (prefix defaults to the part name), so one
        subsystem's ``*_equations`` function can be used stand-alone and coupled alike.
        """
        root = self._root
        if not isinstance(root.params, CompositeParameters) or part not in root.params.parts:
            raise SignalError(f"subsystem: {part!r} is not a part of {root.name!r}'s parameters")
        child = object.__new__(ModelBuilder)
        child.name = root.name
        child.description = root.description
        child.params = root.params.parts[part]
        child.p = getattr(root.p, part)
        child._p_sym = root._p_sym
        child.prefix = (prefix if prefix is not None else part) + "_"
        child._root = root
        return child

    def _full(self, name: str) -> str:
        return self.prefix + name

    def _signal(self, kind, name, unit, description, display, scale, nominal, low, high):
        root = self._root
        name = self._full(name)
        _check_name(name, root._taken[kind])
        root._taken[kind].add(name)
        if not _is_symbolic(scale) and not scale > 0:
            raise SignalError(f"{kind} {name!r}: scale must be > 0")
        from .units import display_unit  # the one display-unit policy

        return Signal(name, unit, description, display_unit(unit, display), _number(scale),
                      _number(nominal), low, high)

    def state(self, name: str, unit: str, description: str, *, scale: float,
              nominal: float = 0.0, display: str | None = None, low: float | None = None,
              high: float | None = None) -> ca.SX:
        """Declare a state; returns its symbol. ``nominal`` is the initial guess."""
        sig = self._signal("state", name, unit, description, display, scale, nominal, low, high)
        sym = ca.SX.sym(sig.name)
        self._root._states.append((sig, sym))
        return sym

    def input(self, name: str, unit: str, description: str, *, nominal: float, scale: float,
              display: str | None = None, low: float | None = None,
              high: float | None = None) -> ca.SX:
        """Declare an input; ``nominal`` is its value when a simulation does not give one."""
        sig = self._signal("input", name, unit, description, display, scale, nominal, low, high)
        sym = ca.SX.sym(sig.name)
        self._root._inputs.append((sig, sym))
        return sym

    def output(self, name: str, unit: str, description: str, expr, *, scale: float = 1.0,
               display: str | None = None) -> None:
        """Declare an output ``y = h(x, u, p)``."""
        sig = self._signal("output", name, unit, description, display, scale, 0.0, None, None)
        self._root._outputs.append((sig, ca.SX(expr)))

    def set_rated(self, name: str, value: float) -> None:
        """Declare the rated value (SI) of the states, inputs and outputs named ``name``
        (:attr:`Signal.rated`: what ``70 %`` means on the command line)."""
        import dataclasses
        import math

        root, name = self._root, self._full(name)
        if not _is_symbolic(value) and not (math.isfinite(value) and value > 0):
            raise SignalError(f"{name}: rated value must be a positive number")
        found = False
        for group in (root._states, root._inputs, root._outputs):  # every kind so named
            for k, (sig, sym) in enumerate(group):
                if sig.name == name:
                    group[k] = (dataclasses.replace(sig, rated=_number(value)), sym)
                    found = True
        if not found:
            raise SignalError(f"set_rated: no signal {name!r}")

    def set_rhs(self, state_name: str, expr) -> None:
        """Set ``d(state)/dt``."""
        root, state_name = self._root, self._full(state_name)
        if state_name not in root._taken["state"]:
            raise SignalError(f"set_rhs: unknown state {state_name!r}")
        if state_name in root._rhs:
            raise SignalError(f"set_rhs: state {state_name!r} already has a right-hand side")
        root._rhs[state_name] = ca.SX(expr)

    def set_guess(self, guesses: Mapping[str, float]) -> None:
        """Replace the nominal (initial-guess) values of declared states, by full name.

        Coupled plants use it to start the nominal-state solve from their parts' own
        steady states; names not declared are an error.
        """
        root = self._root
        unknown = [k for k in guesses if k not in root._taken["state"]]
        if unknown:
            raise SignalError(f"set_guess: unknown state {unknown[0]!r}")
        root._states[:] = [(dataclasses.replace(sig, nominal=_number(guesses[sig.name]))
                            if sig.name in guesses else sig, sym)
                           for sig, sym in root._states]

    def domain(self, *names: str, low: float | None = None, high: float | None = None,
               reason: str) -> None:
        """Declare a bound of the physical domain on states or outputs (declared before or
        after this call): ``low <= value <= high`` in SI. The integration stops at the
        instant a trajectory crosses it (see :class:`DomainBound`)."""
        if low is None and high is None:
            raise SignalError("domain: give low, high or both")
        for name in names:
            self._root._domain.append(DomainBound(self._full(name), low, high, reason))

    def hold_for_nominal(self, **values: float) -> None:
        """States held at these values (SI) when the nominal initial state is solved.

        The nominal initial state is the steady state at nominal inputs with these
        states held and their own equations dropped (e.g. an integrating piston held
        at mid-stroke).
        """
        root = self._root
        for k, v in values.items():
            k = self._full(k)
            if k not in root._taken["state"]:
                raise SignalError(f"hold_for_nominal: unknown state {k!r}")
            root._hold[k] = _number(v)

    def build(self, rebuild: Callable[[ParameterSet], Plant] | None = None) -> Plant:
        """Freeze the declarations into a :class:`Plant`."""
        if self._root is not self:
            raise SignalError("build() is called on the coupled plant's builder, not a part")
        missing = [s.name for s, _ in self._states if s.name not in self._rhs]
        if missing:
            raise SignalError(f"{self.name}: state {missing[0]!r} has no right-hand side")
        x = ca.vertcat(*[s for _, s in self._states])
        u = ca.vertcat(*[s for _, s in self._inputs])
        f = ca.vertcat(*[self._rhs[s.name] for s, _ in self._states])
        h = ca.vertcat(*[e for _, e in self._outputs])
        known = {s.name for s, _ in self._states} | {s.name for s, _ in self._outputs}
        unknown = [d.name for d in self._domain if d.name not in known]
        if unknown:
            raise SignalError(f"{self.name}: domain bound on unknown signal {unknown[0]!r}")
        return Plant(
            name=self.name,
            description=self.description,
            params=self.params,
            states=tuple(s for s, _ in self._states),
            inputs=tuple(s for s, _ in self._inputs),
            outputs=tuple(s for s, _ in self._outputs),
            x=x, u=u, p=self._p_sym, f=f, h=h,
            hold=dict(self._hold),
            rebuild=rebuild,
            domain=tuple(self._domain),
        )


class Plant:
    """A nonlinear plant ``dx/dt = f(x, u, p)``, ``y = h(x, u, p)`` with named signals.

    Do not construct directly: use :func:`plants.load` (or a :class:`ModelBuilder`).

    Attributes
    ----------
    name, description : str
    params : ParameterSet
        Numeric parameters (SI); ``p`` in the graph.
    states, inputs, outputs : tuple of Signal
    x, u, p : casadi.SX
        Symbols of states, inputs and parameters.
    f, h : casadi.SX
        Right-hand side and output expressions.
    domain : tuple of DomainBound
        The physical domain every simulated trajectory must stay in.
    """

    def __init__(self, *, name, description, params, states, inputs, outputs, x, u, p, f, h,
                 hold, rebuild, domain=()):
        self.name = name
        self.description = description
        self.params = params
        self.states = states
        self.inputs = inputs
        self.outputs = outputs
        self.x, self.u, self.p, self.f, self.h = x, u, p, f, h
        self._hold = hold
        self._rebuild = rebuild
        self.f_function = ca.Function("f", [x, u, p], [f], ["x", "u", "p"], ["xdot"])
        self.h_function = ca.Function("h", [x, u, p], [h], ["x", "u", "p"], ["y"])
        # a template (built from traced parameters) has no numbers of its own
        traced = getattr(params, "_traced_vector", None) is not None
        self._p_value = None if traced else params.vector()
        self._nominal_state = None
        self.domain = tuple(domain)
        self._template = None

    # ------------------------------------------------------------------ names
    @property
    def state_names(self) -> list[str]:
        return [s.name for s in self.states]

    @property
    def input_names(self) -> list[str]:
        return [s.name for s in self.inputs]

    @property
    def output_names(self) -> list[str]:
        return [s.name for s in self.outputs]

    @property
    def nstates(self) -> int:
        return len(self.states)

    @property
    def ninputs(self) -> int:
        return len(self.inputs)

    @property
    def noutputs(self) -> int:
        return len(self.outputs)

    def _index(self, kind: str, name: str) -> int:
        names = {"state": self.state_names, "input": self.input_names,
                 "output": self.output_names}[kind]
        try:
            return names.index(name)
        except ValueError:
            hint = did_you_mean(name, names)
            raise SignalError(
                f"plant {self.name!r} has no {kind} {name!r}{hint}; {kind}s: {', '.join(names)}"
            ) from None

    def state_index(self, name: str) -> int:
        return self._index("state", name)

    def input_index(self, name: str) -> int:
        return self._index("input", name)

    def output_index(self, name: str) -> int:
        return self._index("output", name)

    def signal(self, name: str) -> Signal:
        """The declaration of a state, input or output by name (states first)."""
        for group in (self.states, self.inputs, self.outputs):
            for s in group:
                if s.name == name:
                    return s
        names = self.state_names + self.input_names + self.output_names
        hint = did_you_mean(name, names)
        raise SignalError(f"plant {self.name!r} has no signal {name!r}{hint}")

    # --------------------------------------------------------------- numerics
    @property
    def parameter_vector(self) -> np.ndarray:
        """The numeric ``p`` of the graph (SI, declaration order)."""
        return self._p_value.copy()

    def nominal_inputs(self) -> np.ndarray:
        return np.array([s.nominal for s in self.inputs], dtype=float)

    def state_scales(self) -> np.ndarray:
        return np.array([s.scale for s in self.states], dtype=float)

    def input_scales(self) -> np.ndarray:
        return np.array([s.scale for s in self.inputs], dtype=float)

    def output_scales(self) -> np.ndarray:
        return np.array([s.scale for s in self.outputs], dtype=float)

    def rhs(self, x, u=None, p=None) -> np.ndarray:
        """Evaluate ``f(x, u, p)`` numerically (defaults: nominal inputs, own parameters)."""
        u = self.nominal_inputs() if u is None else u
        p = self._p_value if p is None else p
        return np.asarray(self.f_function(x, u, p)).ravel()

    def output(self, x, u=None, p=None) -> np.ndarray:
        """Evaluate ``h(x, u, p)`` numerically."""
        u = self.nominal_inputs() if u is None else u
        p = self._p_value if p is None else p
        return np.asarray(self.h_function(x, u, p)).ravel()

    def input_vector(self, values: Mapping[str, float] | None = None, base=None) -> np.ndarray:
        """Input vector from a ``name -> value`` mapping, others from ``base`` or nominal."""
        u = self.nominal_inputs() if base is None else np.array(base, dtype=float)
        for k, v in (values or {}).items():
            u[self.input_index(k)] = float(v)
        return u

    def state_vector(self, values) -> np.ndarray:
        """State vector from an array, a ``name -> value`` mapping (others nominal), or an
        operating point (any object with ``states`` and ``inputs`` arrays)."""
        if values is None:
            return self.nominal_state()
        if hasattr(values, "states") and hasattr(values, "inputs"):
            x = np.asarray(values.states, dtype=float).ravel()
        elif isinstance(values, Mapping):
            x = self.nominal_state()
            for k, v in values.items():
                x[self.state_index(k)] = float(v)
        else:
            x = np.asarray(values, dtype=float).ravel()
        if x.shape != (self.nstates,):
            raise SignalError(
                f"plant {self.name!r}: initial state has {x.size} values, expected {self.nstates}"
            )
        if not np.all(np.isfinite(x)):
            bad = self.state_names[int(np.flatnonzero(~np.isfinite(x))[0])]
            raise SignalError(f"plant {self.name!r}: initial state {bad!r} is not finite")
        return x

    @property
    def held_states(self) -> dict[str, float]:
        """States the plant holds for its nominal (and static) steady states, with their
        values, e.g. ``{"piston_position": 0.03}`` for an integrating actuator: their own
        equations are dropped, so a steady state exists at any input."""
        return dict(self._hold)

    def nominal_state(self) -> np.ndarray:
        """The plant's nominal initial state: steady at nominal inputs, with the states
        named by the builder's ``hold_for_nominal`` held (e.g. the EHSA piston at
        mid-stroke), solved by Newton on the exact Jacobian."""
        if self._nominal_state is None:
            self._nominal_state = self._solve_nominal_state()
        return self._nominal_state.copy()

    def _solve_nominal_state(self) -> np.ndarray:
        x0 = np.array([s.nominal for s in self.states], dtype=float)
        held = [self.state_index(k) for k in self._hold]
        for k, v in self._hold.items():
            x0[self.state_index(k)] = v
        free = [i for i in range(self.nstates) if i not in held]
        if not free:
            return x0
        scale = self.state_scales()[free]
        z = ca.SX.sym("z", len(free))
        xs = ca.SX(x0)
        for j, i in enumerate(free):
            xs[i] = z[j] * scale[j]
        fsub = ca.substitute(self.f, self.x, xs)
        fsub = ca.substitute(fsub, ca.vertcat(self.u, self.p),
                             ca.DM(np.concatenate([self.nominal_inputs(), self._p_value])))
        rows = free
        g = ca.Function("g", [z], [fsub[rows] * 1.0])
        # scale each residual by its state's scale so that pressures and positions weigh alike
        gscaled = ca.Function("gs", [z], [g(z) / ca.DM(scale)])
        solver = ca.rootfinder("nominal", "newton", gscaled,
                               {"abstol": 1e-12, "max_iter": 200, "error_on_fail": False,
                                "show_eval_warnings": False})
        zsol = np.asarray(solver(x0[free] / scale)).ravel()
        res = np.abs(np.asarray(gscaled(zsol)).ravel())
        if not np.all(np.isfinite(zsol)) or res.max() > 1e-6:
            worst = free[int(np.argmax(res))]
            raise SteadyStateError(
                f"plant {self.name!r}: nominal state did not converge; largest residual "
                f"{res.max():.3g} in d({self.state_names[worst]})/dt"
            )
        x = x0.copy()
        x[free] = zsol * scale
        return x

    # ------------------------------------------------------------ derivations
    def with_params(self, overrides: Mapping | ParameterSet) -> Plant:
        """The same plant with other parameter values (a new graph is not needed for
        numbers, but a new plant keeps provenance and nominal inputs consistent)."""
        if isinstance(overrides, (ParameterSet, CompositeParameters)):
            params = overrides
        else:
            params = self.params.replace(overrides)
        if self._rebuild is None:
            raise SignalError(f"plant {self.name!r} cannot be rebuilt with new parameters")
        return self._rebuild(params)

    def with_values(self, params: Mapping | ParameterSet) -> Plant:
        """The same plant with other parameter values on the same graph: "same graph,
        new numbers".

        The graph ``f(x, u, p)``, ``h(x, u, p)`` does not depend on the numbers, only the
        declarations do (nominal guesses, ranges, held values: the builders compute them
        from the numeric parameters). They are taken from the plant's template, built once
        from traced parameters (:meth:`~plants.parameters.ParameterSet.traced`), in which
        each of them is an expression of ``p``, evaluated here at the new numbers. The
        returned plant shares the graph, its functions and, when no scale nor domain
        bound depends on a parameter, every structural cache (the compiled fast path,
        integrators, trim problems), so a sample of a Monte Carlo run substitutes numbers
        only (the nominal state is still solved per plant, on the graph with the numbers
        substituted, as :meth:`with_params` does: the same rounding). The same values as
        :meth:`with_params`, bitwise (tested); a plant whose builder
        cannot be traced (a Python branch on a parameter value, a coupled plant) takes
        :meth:`with_params`.

        Parameters
        ----------
        params : mapping or ParameterSet
            Overrides of this plant's parameters (checked as :meth:`with_params`
            checks them), or a complete set.
        """
        if isinstance(params, (ParameterSet, CompositeParameters)):
            new = params
        else:
            new = self.params.replace(params)
        template = _template_of(self)
        if template is None:
            return self.with_params(new)
        return template.realize(new, self._rebuild)

    def nlsys(self):
        """The plant as a python-control ``NonlinearIOSystem`` with the same signal names.

        The update and output functions evaluate the same CasADi graph as
        :meth:`simulate`; this is the interoperability path (and the baseline of the
        benchmarks), not the fast one.
        """
        import control  # lazy: python-control would double the time of `import plants`

        f, h, p = self.f_function, self.h_function, self._p_value

        def updfcn(t, x, u, params=None):
            return np.asarray(f(x, u, p)).ravel()

        def outfcn(t, x, u, params=None):
            return np.asarray(h(x, u, p)).ravel()

        return control.nlsys(
            updfcn, outfcn, inputs=self.input_names, outputs=self.output_names,
            states=self.state_names, name=self.name,
        )

    # ------------------------------------------------------------------ ranges
    def check_inputs(self, inputs: Mapping | None, t=None, *, check_ranges: bool = True,
                     base=None) -> None:
        """Check input values (``name -> constant, array over t or callable``, SI; a
        callable is sampled on ``t``) and the ``base`` input vector against the declared
        ranges; see :mod:`plants.ranges`."""
        check_inputs(self, inputs, t, check_ranges=check_ranges, base=base)

    def check_state(self, x, *, check_ranges: bool = True) -> None:
        """Check a state vector (SI) against the states' declared ranges."""
        check_state(self, x, check_ranges=check_ranges)

    def check_value(self, name: str, value: float, *, check_ranges: bool = True) -> float:
        """Check one state or input value (SI) against its declared range; returns it."""
        return check_signal(self, name, value, check_ranges=check_ranges)

    def simulate(self, t: Sequence[float], inputs: Mapping | None = None, x0=None, *,
                 rtol: float = 1e-6, atol: float = 1e-8, max_steps: int = 100000,
                 breakpoints: Sequence[float] | None = None, check_ranges: bool = True):
        """Simulate the plant with CVODES (BDF, exact Jacobian) on the time grid ``t``.

        Parameters
        ----------
        t : array_like
            Strictly increasing output times [s], at least two.
        inputs : mapping, optional
            ``input name -> value``: a constant (from ``t[0]``), an array over ``t``
            (linear between samples) or a callable of time (called at the samples and the
            interval midpoints). Over each output interval an input is held at its
            midpoint value; the integrator restarts where a held input jumps (see
            :mod:`plants.simulation`). Inputs not given keep their nominal values, or,
            when ``x0`` is an operating point, that operating point's input values.
        x0 : array, mapping, operating point, optional
            Initial state; default :meth:`nominal_state`.
        rtol, atol : float
            Relative tolerance; absolute tolerance relative to each state's scale (both
            finite, > 0; ``rtol < 1``).
        max_steps : int
            Largest number of CVODES steps of the whole run (bounded work).
        breakpoints : sequence of float, optional
            Known times of input edges [s]: the integrator restarts there; one strictly
            inside an output interval splits it, the inputs held on either side.
        check_ranges : bool
            Check the inputs (callables sampled on ``t``) and the initial state against
            their declared ranges before integrating (default). ``False`` is the explicit
            opt-out of a deliberate study outside them.

        Returns
        -------
        control.TimeResponseData
            With named states, inputs and outputs, finite and inside :attr:`domain`, and
            ``out_of_range``: the list of the out-of-range values let through (empty when
            every value was in range).

        Raises
        ------
        SignalError
            Bad grid, tolerances, inputs or initial state; an input or the initial state
            outside its declared range, or a grid with more samples than fit the memory
            budget (:mod:`plants.limits`).
        SimulationError
            If the integrator fails, the work exceeds ``max_steps`` or the trajectory
            leaves the physical domain: with the time, and the signal and bound crossed.
        """
        # lazy: plants.simulation imports python-control, which would double `import plants`
        from .simulation import check_input_mapping, simulate, time_grid

        grid = time_grid(t)
        check_input_mapping(inputs)
        check_samples(grid.size, self.nstates + self.ninputs + self.noutputs,
                      f"simulate {self.name}")
        from_op = x0 is not None and hasattr(x0, "states") and hasattr(x0, "inputs")
        with collect(check_ranges) as allowed:
            self.check_state(self.state_vector(x0))
            self.check_inputs(inputs, grid, base=x0.inputs if from_op else None)
        response = simulate(self, t, inputs=inputs, x0=x0, rtol=rtol, atol=atol,
                            max_steps=max_steps, breakpoints=breakpoints)
        response.out_of_range = list(allowed)
        return response

    def __repr__(self):
        return (f"<Plant {self.name!r}: {self.nstates} states, {self.ninputs} inputs, "
                f"{self.noutputs} outputs>")


# ------------------------------------------------------- same graph, new numbers
#: the declaration fields a template evaluates from ``p`` (where the builder used a
#: parameter's number)
_SIGNAL_FIELDS = ("scale", "nominal", "low", "high", "rated")
#: structural caches a template's plants share (plants.simulation's compiled fast path,
#: integrators and output maps, keyed on the plant's __dict__)
_SHARED_CACHES = ("_simulation", "_integrators", "_output_maps")
_TEMPLATES: dict = {}


class _Template:
    """A plant built once from traced parameters: its graph, and its declarations as one
    function ``metadata(p)`` (see :meth:`Plant.with_values`)."""

    def __init__(self, plant: Plant):
        self.plant = plant
        exprs, self.slots = [], []
        for group in ("states", "inputs", "outputs"):
            for k, sig in enumerate(getattr(plant, group)):
                for fld in _SIGNAL_FIELDS:
                    v = getattr(sig, fld)
                    if _is_symbolic(v):
                        self.slots.append((group, k, fld))
                        exprs.append(v)
        for name, v in plant._hold.items():
            if _is_symbolic(v):
                self.slots.append(("hold", name, None))
                exprs.append(v)
        for k, bound in enumerate(plant.domain):
            for fld in ("low", "high"):
                if _is_symbolic(getattr(bound, fld)):
                    self.slots.append(("domain", k, fld))
                    exprs.append(getattr(bound, fld))
        self.metadata = (ca.Function("metadata", [plant.p], [ca.vertcat(*exprs)])
                         if exprs else None)
        # scales shape the scaled ODE and the trim problems, domain bounds the domain
        # checks: with either depending on p, each plant keeps its own caches
        self.shared = not any(fld == "scale" or group == "domain"
                              for group, _k, fld in self.slots)
        self.caches = {name: {} for name in _SHARED_CACHES}
        self.functions: dict = {}  # linearize.functions' cache of the shared graph

    def realize(self, params, rebuild) -> Plant:
        """The plant of this graph at the numbers ``params`` (a checked parameter set):
        its declarations evaluated, the graph and (when shared) the caches this
        template's; ``rebuild`` is what its :meth:`Plant.with_params` calls."""
        t = self.plant
        values = (np.asarray(self.metadata(params.vector()), dtype=float).ravel()
                  if self.metadata is not None else ())
        groups = {g: list(getattr(t, g)) for g in ("states", "inputs", "outputs")}
        hold = dict(t._hold)
        domain = list(t.domain)
        changes: dict = {}
        for (group, k, fld), v in zip(self.slots, values):
            v = float(v)
            if group == "hold":
                hold[k] = v
            else:
                changes.setdefault((group, k), {})[fld] = v
        for (group, k), fields in changes.items():
            if group == "domain":
                domain[k] = dataclasses.replace(domain[k], **fields)
                continue
            sig = groups[group][k] = dataclasses.replace(groups[group][k], **fields)
            if not (math.isfinite(sig.scale) and sig.scale > 0):
                raise SignalError(f"{group[:-1]} {sig.name!r}: scale must be > 0")
            if sig.rated is not None and not (math.isfinite(sig.rated) and sig.rated > 0):
                raise SignalError(f"{sig.name}: rated value must be a positive number")
        new = object.__new__(Plant)
        new.__dict__.update(
            name=t.name, description=t.description, params=params,
            states=tuple(groups["states"]), inputs=tuple(groups["inputs"]),
            outputs=tuple(groups["outputs"]), x=t.x, u=t.u, p=t.p, f=t.f, h=t.h,
            _hold=hold, _rebuild=rebuild, f_function=t.f_function, h_function=t.h_function,
            _p_value=params.vector(), _nominal_state=None, domain=tuple(domain),
            _template=self)
        if self.shared:
            new.__dict__.update(self.caches)
        return new


def _template_of(plant: Plant) -> _Template | None:
    """The template of ``plant``'s structure (built on first use, kept per builder and
    plant name), or None when its builder cannot be traced."""
    if getattr(plant, "_template", None) is not None:
        return plant._template
    params = plant.params
    if plant._rebuild is None or not isinstance(params, ParameterSet):
        return None
    cells = tuple(c.cell_contents if isinstance(c.cell_contents, (str, int, float)) else
                  id(c.cell_contents) for c in (plant._rebuild.__closure__ or ()))
    key = (plant._rebuild.__code__, cells, plant.name, type(params))
    if key not in _TEMPLATES:
        try:
            built = plant._rebuild(type(params).traced())
            template = _Template(built)
        except Exception:  # a builder that branches on a number cannot be traced
            template = None
        if template is not None and not _same_structure(template.plant, plant):
            template = None
        _TEMPLATES[key] = template
    return _TEMPLATES[key]


def _same_structure(a: Plant, b: Plant) -> bool:
    """Same signals (names, units) and dimensions: a template may stand for ``b``."""
    def names(p):
        return [(s.name, s.unit) for g in (p.states, p.inputs, p.outputs) for s in g]

    return (names(a) == names(b) and a.p.numel() == b.p.numel()
            and sorted(a._hold) == sorted(b._hold) and len(a.domain) == len(b.domain))
