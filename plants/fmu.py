"""Plants as FMUs: FMI 2.0 Model Exchange and Co-Simulation from the plant's CasADi graph.

:func:`write_fmu` writes a plant (``igv``, ``pts``, ``fcu``, ``engine``, ``turboshaft``)
as one ``.fmu`` file for a hardware-in-the-loop rig or any FMI importer:

- **Equations**: CasADi's code generator writes C for the plant's own graph: the
  right-hand side ``f(x, u, p)`` and the outputs ``h(x, u, p)``, the dense state Jacobian
  ``df/dx`` and the forward directional derivative of both (the FMU's
  ``fmi2GetDirectionalDerivative``). The generated C is compiled once (``gcc -O1`` by
  default: as fast as -O2 and compiled in a third of the time; ``optimization="-O0"``
  compiles the engine's and the turboshaft's in seconds, runs half as fast and gives the
  same numbers) and cached on disk
  (:func:`plants.compiled.cache_folder`), keyed by the code, the CasADi version and the
  flags; the small FMI wrapper (``plants/fmu_template/fmu2.c``)
  and the tables of start values are compiled and linked on every export.
- **Variables** (``modelDescription.xml``, structured names): ``states.NAME`` and
  ``der(states.NAME)``, ``inputs.NAME``, ``outputs.NAME``, ``parameters.NAME`` (a coupled
  plant's ``parameters.fcu.NAME``) with their SI unit (unit definitions with SI base
  exponents and the display units), description, start value and declared range; the
  parameters are tunable; ``solver.step_size`` is the Co-Simulation step.
- **Initialization**: ``fmi2ExitInitializationMode`` solves the steady state at the
  inputs and parameters then set, by Newton on the exact Jacobian in scaled variables
  (the C twin of :meth:`plants.model.Plant.nominal_state`), by continuation from the
  exported operating point when that fails; the states the plant holds
  for its nominal state (the EHSA piston) keep their start values (``initial="exact"``),
  the others are iteration variables (``initial="approx"``, started from the Python
  steady state at the exported parameters).
- **FMU state**: ``fmi2GetFMUstate``/``fmi2SetFMUstate``/``fmi2FreeFMUstate`` save and
  restore every real, the time and the mode; serialized with the model's GUID.
- **Co-Simulation** embeds the fixed-step RODAS3 of
  :func:`plants.integration.rosenbrock_integrator` (same coefficients), the inputs held
  over each communication step, in equal steps no longer than ``solver.step_size``.

The file is written under a temporary name in the target's folder and renamed into
place: a reader sees no file, the old one, or the whole new one.
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import subprocess
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping
from datetime import datetime, timezone
from pathlib import Path

import casadi as ca
import numpy as np

from .compiled import cache_folder
from .errors import ArgumentTypeError, ExportError
from .integration import RODAS3
from .model import Plant
from .registry import load
from .units import from_si, ureg

__all__ = ["write_fmu", "FMU_COMPILE_FLAGS", "OPTIMIZATION_LEVELS", "DEFAULT_OPTIMIZATION",
           "DEFAULT_COSIM_STEP", "COSIM_STEPS"]

#: compiler flags of the FMU's shared library besides the optimization level (the CasADi
#: part is cached with them and its level)
FMU_COMPILE_FLAGS = ("-fPIC", "-fvisibility=hidden")
#: optimization levels of the plant's generated C; the FMI wrapper is always -O2 (small)
OPTIMIZATION_LEVELS = ("-O0", "-O1", "-O2")
#: the default: -O1 runs the engine's FMU as fast as -O2 (85 us a RODAS3 step) and
#: compiles its 3.8 MB of straight-line generated C in 19 s of gcc CPU instead of 51 s
#: (register allocation over ~10^5 temporaries dominates); -O0 compiles it in 6 s and
#: runs at half the speed, with the same numbers (bit-identical: docs/export.md)
DEFAULT_OPTIMIZATION = "-O1"
#: the level of the FMI wrapper
WRAPPER_OPTIMIZATION = "-O2"

#: default largest RODAS3 step of the Co-Simulation interface [s]: 16 steps over a
#: period of the EHSA's 630 Hz hydraulic mode (the FCU's and the turboshaft's hydraulics
#: alike); the engine alone has no mode that fast: at 1 ms it agrees with 10 us steps to
#: 1e-7 (docs/export.md)
DEFAULT_COSIM_STEP = 1e-4
COSIM_STEPS = {"engine": 1e-3}

TEMPLATE = Path(__file__).with_name("fmu_template")
_TEMPLATE_FILES = ("fmu2.c", "fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")

#: SI base dimensions of pint -> FMI BaseUnit attributes
_BASE = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[current]": "A",
         "[temperature]": "K", "[substance]": "mol", "[luminosity]": "cd"}


def write_fmu(plant: str, path, parameters: Mapping | None = None, *,
              optimization: str = DEFAULT_OPTIMIZATION) -> Path:
    """Write ``plant`` as an FMI 2.0 FMU (Model Exchange and Co-Simulation, linux64).

    Parameters
    ----------
    plant : str
        A registered plant: ``igv``, ``pts``, ``fcu``, ``engine``, ``turboshaft``.
    path : str or os.PathLike
        The ``.fmu`` file to write (replaced atomically when it exists).
    parameters : mapping, optional
        Parameter overrides by name (SI numbers or strings with units, as
        :func:`plants.load`; a coupled plant's as ``part.name``): the FMU's start values,
        and the steady state its states start from.
    optimization : {"-O1", "-O0", "-O2"}
        gcc's optimization level for the plant's CasADi-generated C (the FMI wrapper is
        always compiled at -O2). -O1 (default) runs as fast as -O2 and compiles in a
        third of its time; -O0 compiles the engine's code in about 6 s of CPU (-O1: 19 s,
        -O2: 51 s) and runs at half the speed, with the same numbers (see
        docs/export.md). Recorded in the model description's ``generationTool``.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    UnknownPlantError, ParameterError, ArgumentTypeError
        An unknown plant, a bad parameter (unknown, wrong unit, out of range).
    SteadyStateError
        The steady state at these parameters does not converge.
    ExportError
        A target that is not a writable ``.fmu`` file, no C compiler (gcc or cc on the
        PATH), a compilation that failed.
    """
    if optimization not in OPTIMIZATION_LEVELS:
        raise ExportError(f"optimization {optimization!r}: give one of "
                          f"{', '.join(OPTIMIZATION_LEVELS)}")
    target = _check_target(path)
    cc = _compiler()
    if parameters is not None and not isinstance(parameters, Mapping):
        raise ArgumentTypeError(f"parameters: expected a mapping name -> value, got "
                                f"{type(parameters).__name__}")
    model = load(plant, dict(parameters) if parameters else None)
    x0 = model.nominal_state()
    ident = f"turboctl_{model.name}"
    functions = _functions(model, ident)
    sizes = {k: max(getattr(f, k)() for f in functions)
             for k in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
    variables = _variables(model, x0)
    description, guid = _model_description(model, variables, ident, optimization)
    header = _model_header(model, variables, guid, ident, sizes)
    try:
        with tempfile.TemporaryDirectory(dir=target.parent, prefix=".turboctl-fmu-") as tmp:
            build = Path(tmp)
            source, c_header = _generate(functions, build)
            obj = _casadi_object(cc, source, build, optimization)
            (build / "model.h").write_text(header)
            library = build / f"{ident}.so"
            _run([cc, WRAPPER_OPTIMIZATION, *FMU_COMPILE_FLAGS, "-shared", "-I", str(TEMPLATE),
                  "-I", str(build), "-o", str(library), str(TEMPLATE / "fmu2.c"), str(obj), "-lm"],
                 "the FMU wrapper")
            archive = build / "out.fmu"
            with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", description)
                z.write(library, f"binaries/linux64/{ident}.so")
                z.writestr("sources/model_casadi.c", source)
                z.writestr("sources/model_casadi.h", c_header)
                z.writestr("sources/model.h", header)
                for name in _TEMPLATE_FILES:
                    z.write(TEMPLATE / name, f"sources/{name}")
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(archive, 0o666 & ~umask)
            os.replace(archive, target)  # atomic: the old file or the whole new one
    except OSError as exc:
        raise ExportError(f"{target}: cannot be written ({exc.strerror or exc})") from None
    return target


# ----------------------------------------------------------------------- checks


def _check_target(path) -> Path:
    """``path`` as an absolute ``.fmu`` file path in a writable folder, or an ExportError
    saying what is wrong (checked before any computation)."""
    if not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(f"FMU path: expected a file name, got {type(path).__name__}")
    if isinstance(path, str) and not path.strip():
        raise ExportError("FMU path: an empty name is not a file")
    target = Path(path).expanduser().absolute()
    if target.suffix != ".fmu":
        raise ExportError(f"{path}: an FMU file's name ends in .fmu")
    if target.is_dir():
        raise ExportError(f"{path}: is a folder; give the .fmu file to write")
    folder = target.parent
    if folder.exists() and not folder.is_dir():
        raise ExportError(f"{path}: {folder} is a file, not a folder")
    if not folder.is_dir():
        raise ExportError(f"{path}: no such folder {folder}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ExportError(f"{path}: cannot write into the folder {folder}")
    return target


def _compiler() -> str:
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise ExportError("no C compiler: writing an FMU needs gcc (or cc) on the PATH")
    return cc


def _run(command: list[str], what: str) -> None:
    try:
        subprocess.run(command, check=True, capture_output=True, timeout=1800)
    except subprocess.CalledProcessError as exc:
        lines = (exc.stderr or b"").decode(errors="replace").strip().splitlines()
        errors = [line for line in lines if "error" in line] or lines
        raise ExportError(f"compiling {what} failed ({command[0]}): "
                          f"{errors[0] if errors else 'exit status ' + str(exc.returncode)}"
                          ) from None
    except (OSError, subprocess.SubprocessError) as exc:
        raise ExportError(f"compiling {what} failed ({command[0]}): {exc}") from None


# ------------------------------------------------------------------ generated C


def _functions(model: Plant, ident: str) -> list[ca.Function]:
    """The four CasADi functions the FMU calls, all of the plant's one graph: f, h, the
    dense df/dx (Newton and RODAS3) and the forward derivative of f and h along
    (dx, du). Outputs are dense: the C side reads every entry."""
    x, u, p = model.x, model.u, model.p
    xu = ca.vertcat(x, u)
    dx = ca.SX.sym("dx", model.nstates)
    du = ca.SX.sym("du", model.ninputs)
    seed = ca.vertcat(dx, du)
    return [
        ca.Function(f"{ident}_f", [x, u, p], [ca.densify(model.f)]),
        ca.Function(f"{ident}_h", [x, u, p], [ca.densify(model.h)]),
        ca.Function(f"{ident}_jac", [x, u, p], [ca.densify(ca.jacobian(model.f, x))]),
        ca.Function(f"{ident}_fwd", [x, u, p, dx, du],
                    [ca.densify(ca.jtimes(model.f, xu, seed)),
                     ca.densify(ca.jtimes(model.h, xu, seed))]),
    ]


def _generate(functions: list[ca.Function], build: Path) -> tuple[str, str]:
    gen = ca.CodeGenerator("model_casadi.c", {"with_header": True})
    for f in functions:
        gen.add(f)
    gen.generate(str(build) + os.sep)
    return (build / "model_casadi.c").read_text(), (build / "model_casadi.h").read_text()


def _casadi_object(cc: str, source: str, build: Path, optimization: str) -> Path:
    """The compiled CasADi code, from the disk cache or compiled now (and cached: written
    under a unique name and renamed, so concurrent exports never read a partial file)."""
    flags = (optimization, *FMU_COMPILE_FLAGS)
    key = hashlib.sha256((source + ca.__version__ + " ".join(flags)
                          + cc).encode()).hexdigest()[:20]
    folder = cache_folder()
    cached = folder / f"fmu-{key}.o"
    if cached.exists():
        return cached
    out = build / "model_casadi.o"
    # -DCASADI_SYMBOL_EXPORT= : the generated functions stay private to the FMU's library
    _run([cc, *flags, "-DCASADI_SYMBOL_EXPORT=", "-c", "-o", str(out),
          str(build / "model_casadi.c")], "the plant's generated C")
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".fmu-", suffix=".o")
        with os.fdopen(fd, "wb") as fh:
            fh.write(out.read_bytes())
        os.replace(tmp, cached)
    except OSError:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        return out  # an unwritable cache costs time, not the export
    return cached


def _c_double(v: float) -> str:
    if not math.isfinite(v):
        raise ExportError(f"internal: a non-finite constant {v!r} in the FMU tables")
    return repr(float(v))


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _table(ctype: str, name: str, values: list[str]) -> str:
    body = ",\n    ".join(", ".join(values[i:i + 6]) for i in range(0, len(values), 6))
    return f"static const {ctype} {name}[] = {{\n    {body}\n}};\n"


# ----------------------------------------------------------------- the variables


class _Variable:
    """One FMI ScalarVariable (a real), by value reference = position."""

    def __init__(self, name, description, causality, variability, unit, *, start=None,
                 initial=None, low=None, high=None, low_open=False, high_open=False,
                 display=None, nominal=None, derivative=None, bounded=False):
        self.name, self.description = name, description
        self.causality, self.variability, self.initial = causality, variability, initial
        self.unit, self.display, self.start, self.nominal = unit, display, start, nominal
        self.low, self.high, self.low_open, self.high_open = low, high, low_open, high_open
        self.derivative, self.bounded = derivative, bounded


def _derivative_unit(unit: str) -> str:
    """The unit of a state's time derivative, in the plants' notation (``m/s**2``)."""
    return format(ureg.Unit(f"({unit or 1})/s"), "~C")


def _variables(model: Plant, x0: np.ndarray) -> list[_Variable]:
    nx = model.nstates
    held = model.held_states
    out = []
    for s, v in zip(model.states, x0):
        inside = (s.low is None or s.low <= v) and (s.high is None or v <= s.high)
        how = ("held at its start value by the initial steady state" if s.name in held
               else "initial value from the steady state")
        out.append(_Variable(f"states.{s.name}", f"{s.description} ({how})", "local",
                             "continuous", s.unit, start=float(v),
                             initial="exact" if s.name in held else "approx",
                             low=s.low if inside else None, high=s.high if inside else None,
                             display=s.display_unit, nominal=s.scale))
    for k, s in enumerate(model.states):
        out.append(_Variable(f"der(states.{s.name})", f"time derivative of {s.description}",
                             "local", "continuous", _derivative_unit(s.unit),
                             derivative=k + 1))
    for s in model.inputs:
        out.append(_Variable(f"inputs.{s.name}", s.description, "input", "continuous",
                             s.unit, start=s.nominal, low=s.low, high=s.high,
                             display=s.display_unit, bounded=True))
    for s in model.outputs:
        out.append(_Variable(f"outputs.{s.name}", s.description, "output", "continuous",
                             s.unit, display=s.display_unit))
    rows = {r["name"]: r for r in model.params.table()}
    values = model.parameter_vector
    for name, value in zip(model.params.names(), values):
        spec = model.params.spec(name)
        row = rows.get(name, {})
        prov = row.get("provenance", "")
        src = row.get("source", "")
        note = f" [{prov}{': ' + src if src else ''}]" if prov else ""
        out.append(_Variable(f"parameters.{name}", spec.description + note, "parameter",
                             "tunable", spec.unit, start=float(value), initial="exact",
                             low=spec.low, high=spec.high, low_open=spec.low_open,
                             high_open=spec.high_open, display=spec.display_unit,
                             bounded=True))
    out.append(_Variable("solver.step_size", "Co-Simulation only: the largest step of the "
                         "embedded fixed-step RODAS3 (each communication step is split "
                         "into equal steps no longer than this)", "parameter", "tunable",
                         "s", start=COSIM_STEPS.get(model.name, DEFAULT_COSIM_STEP),
                         initial="exact", low=1e-9, high=1.0,
                         display="ms", bounded=True))
    assert len(out) == 2 * nx + model.ninputs + model.noutputs + len(values) + 1
    return out


def _base_unit(unit: str) -> dict[str, str] | None:
    """FMI BaseUnit attributes of an SI unit (exponents of kg, m, s, A, K, mol, cd, rad),
    or None when an exponent is not an integer (FMI 2.0 cannot say K^0.5)."""
    u = ureg.Unit(unit)
    exps = {_BASE[k]: v for k, v in u.dimensionality.items()}
    rad = sum(v for k, v in u._units.items() if k == "radian")
    if rad:
        exps["rad"] = rad
    if any(float(v) != int(v) for v in exps.values()):
        return None
    attrs = {k: str(int(v)) for k, v in exps.items() if int(v) != 0}
    factor = float(ureg.Quantity(1.0, u).to_base_units().magnitude)
    if not math.isclose(factor, 1.0, rel_tol=1e-12):
        attrs["factor"] = repr(factor)
    return attrs


def _display_unit(unit: str, display: str) -> tuple[float, float]:
    """FMI DisplayUnit ``factor``, ``offset``: display = factor * value + offset."""
    offset = from_si(0.0, unit, display)
    return from_si(1.0, unit, display) - offset, offset


def _model_description(model: Plant, variables: list[_Variable], ident: str,
                       optimization: str) -> tuple[str, str]:
    """The modelDescription.xml text and its GUID (a hash of the text without date)."""
    nx, nu = model.nstates, model.ninputs
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": f"turboctl.{model.name}",
        "guid": "@GUID@",
        "description": model.description or model.name,
        "generationTool": f"turboctl {_version()} (CasADi {ca.__version__}; its C "
                          f"compiled with gcc {optimization})",
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })
    common = {"modelIdentifier": ident, "canGetAndSetFMUstate": "true",
              "canSerializeFMUstate": "true", "providesDirectionalDerivative": "true",
              "canNotUseMemoryManagementFunctions": "false"}
    me = ET.SubElement(root, "ModelExchange", {**common,
                                                # the domain is checked there
                                                "completedIntegratorStepNotNeeded": "false"})
    cs = ET.SubElement(root, "CoSimulation", {**common,
                                               "canHandleVariableCommunicationStepSize":
                                                   "true"})
    for el in (me, cs):
        files = ET.SubElement(el, "SourceFiles")
        for f in ("fmu2.c", "model_casadi.c"):
            ET.SubElement(files, "File", {"name": f})
    units: dict[str, set[str]] = {}
    for v in variables:
        if v.unit:
            units.setdefault(v.unit, set())
            if v.display and v.display != v.unit:
                units[v.unit].add(v.display)
    ud = ET.SubElement(root, "UnitDefinitions")
    for unit in sorted(units):
        el = ET.SubElement(ud, "Unit", {"name": unit})
        base = _base_unit(unit)
        if base is not None:
            ET.SubElement(el, "BaseUnit", base)
        for disp in sorted(units[unit]):
            factor, offset = _display_unit(unit, disp)
            attrs = {"name": disp, "factor": repr(factor)}
            if offset:
                attrs["offset"] = repr(offset)
            ET.SubElement(el, "DisplayUnit", attrs)
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logStatusError",
                                     "description": "errors (always reported)"})
    ET.SubElement(cats, "Category", {"name": "logAll", "description": "debug messages"})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "tolerance": "1e-06"})
    mv = ET.SubElement(root, "ModelVariables")
    for vr, v in enumerate(variables):
        attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
                 "causality": v.causality, "variability": v.variability}
        if v.initial:
            attrs["initial"] = v.initial
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        real = {}
        if v.unit:
            real["unit"] = v.unit
            if v.display and v.display != v.unit:
                real["displayUnit"] = v.display
        if v.derivative is not None:
            real["derivative"] = str(v.derivative)
        if v.low is not None:
            real["min"] = repr(float(v.low))
        if v.high is not None:
            real["max"] = repr(float(v.high))
        if v.nominal is not None:
            real["nominal"] = repr(float(v.nominal))
        if v.start is not None:
            real["start"] = repr(float(v.start))
        ET.SubElement(sv, "Real", real)
    # ModelStructure: indices are 1-based positions; dependencies from the graph's
    # structural sparsity with respect to the states and inputs
    xu = ca.vertcat(model.x, model.u)
    known = list(range(1, nx + 1)) + [2 * nx + j + 1 for j in range(nu)]
    ms = ET.SubElement(root, "ModelStructure")

    def unknowns(parent, indices, expr):
        sp = ca.jacobian_sparsity(expr, xu) if expr.numel() else None
        for row, index in enumerate(indices):
            deps = sorted(known[c] for c in _row_columns(sp, row))
            ET.SubElement(parent, "Unknown", {"index": str(index),
                                              "dependencies": " ".join(map(str, deps))})

    out_idx = [2 * nx + nu + k + 1 for k in range(model.noutputs)]
    der_idx = [nx + k + 1 for k in range(nx)]
    unknowns(ET.SubElement(ms, "Outputs"), out_idx, model.h)
    unknowns(ET.SubElement(ms, "Derivatives"), der_idx, model.f)
    init = ET.SubElement(ms, "InitialUnknowns")
    approx = [k + 1 for k, v in enumerate(variables[:nx]) if v.initial == "approx"]
    for index in sorted(approx + der_idx + out_idx):
        ET.SubElement(init, "Unknown", {"index": str(index)})
    ET.indent(root)
    text = ET.tostring(root, encoding="unicode")
    guid = "{" + str(uuid.UUID(hashlib.sha256(text.encode()).hexdigest()[:32])) + "}"
    root.set("guid", guid)
    root.set("generationDateAndTime",
             datetime.now(timezone.utc).replace(microsecond=0).isoformat().replace("+00:00",
                                                                                   "Z"))
    xml = '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")
    return xml + "\n", guid


def _row_columns(sp, row: int) -> list[int]:
    if sp is None:
        return []
    rows = sp.get_triplet()
    return [c for r, c in zip(*rows) if r == row]


def _domain_tables(model: Plant) -> str:
    """The plant's domain bounds as C tables: value reference, bounds, text."""
    nx, nu = model.nstates, model.ninputs
    states = {n: i for i, n in enumerate(model.state_names)}
    refs, lows, highs, texts = [], [], [], []
    for b in model.domain:  # a name both state and output is the state, as in simulation
        if b.name in states:
            refs.append(str(states[b.name]))
        else:
            refs.append(str(2 * nx + nu + model.output_index(b.name)))
        lows.append(_c_double(-1e300 if b.low is None else b.low))
        highs.append(_c_double(1e300 if b.high is None else b.high))
        texts.append(_c_string(b.describe(model.signal(b.name).unit)))
    n = len(refs)
    if not n:  # C has no empty arrays
        refs, lows, highs, texts = ["0"], ["0.0"], ["0.0"], ['""']
    return (f"#define NDOMAIN {n}\n"
            + _table("unsigned", "DOMAIN_VR", refs) + _table("double", "DOMAIN_LOW", lows)
            + _table("double", "DOMAIN_HIGH", highs)
            + _table("char *const", "DOMAIN_TEXT", texts))


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("turboctl")
    except Exception:  # not installed (a source checkout): the version is unknown
        return "unknown"


def _model_header(model: Plant, variables: list[_Variable], guid: str, ident: str,
                  sizes: dict) -> str:
    """model.h: sizes, value-reference layout, start values, ranges, names, scales, the
    domain and the RODAS3 coefficients, for fmu2.c."""
    nx, nu, ny, npar = model.nstates, model.ninputs, model.noutputs, model.params.vector().size
    held = model.held_states
    lines = [
        "/* generated by plants/fmu.py for the plant '" + model.name + "': do not edit */",
        f'#define MODEL_GUID "{guid}"',
        f"#define NX {nx}", f"#define NU {nu}", f"#define NY {ny}", f"#define NP {npar}",
        "#define VR_X 0", "#define VR_DX NX", "#define VR_U (2 * NX)",
        "#define VR_Y (VR_U + NU)", "#define VR_P (VR_Y + NY)", "#define VR_STEP (VR_P + NP)",
        "#define NR (VR_STEP + 1)",
        f"#define CG_F {ident}_f", f"#define CG_H {ident}_h", f"#define CG_JAC {ident}_jac",
        f"#define CG_FWD {ident}_fwd",
        f"#define CG_SZ_ARG {max(sizes['sz_arg'], 5)}",
        f"#define CG_SZ_RES {max(sizes['sz_res'], 2)}",
        f"#define CG_SZ_IW {sizes['sz_iw']}", f"#define CG_SZ_W {sizes['sz_w']}",
        "",
    ]
    body = "\n".join(lines)
    start = [v.start if v.start is not None else 0.0 for v in variables]
    body += _table("double", "START", [_c_double(s) for s in start])
    body += _table("double", "LOW", [_c_double(v.low if v.bounded else -1e300)
                                     for v in variables])
    body += _table("double", "HIGH", [_c_double(v.high if v.bounded else 1e300)
                                      for v in variables])
    body += _table("char", "LOW_OPEN", [str(int(v.low_open)) for v in variables])
    body += _table("char", "HIGH_OPEN", [str(int(v.high_open)) for v in variables])
    body += _table("char", "BOUNDED", [str(int(v.bounded)) for v in variables])
    body += _table("double", "SCALE", [_c_double(s.scale) for s in model.states])
    body += _table("char", "HELD", [str(int(s.name in held)) for s in model.states])
    body += _table("char *const", "NAMES", [_c_string(v.name) for v in variables])
    body += _table("char *const", "UNITS", [_c_string(v.unit) for v in variables])
    body += _domain_tables(model)
    a = [[RODAS3["a"].get((i, j), 0.0) for j in range(4)] for i in range(4)]
    c = [[RODAS3["c"].get((i, j), 0.0) for j in range(4)] for i in range(4)]
    body += f"#define RODAS3_GAMMA {_c_double(RODAS3['gamma'])}\n"
    body += ("static const double RODAS3_A[4][4] = {"
             + ", ".join("{" + ", ".join(map(_c_double, r)) + "}" for r in a) + "};\n")
    body += ("static const double RODAS3_C[4][4] = {"
             + ", ".join("{" + ", ".join(map(_c_double, r)) + "}" for r in c) + "};\n")
    body += ("static const double RODAS3_M[4] = {"
             + ", ".join(map(_c_double, RODAS3["m"])) + "};\n")
    return body
