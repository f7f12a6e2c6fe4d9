"""Compiled CasADi functions, cached on disk: the fast path of the long runs.

:func:`compiled` writes a function's C code (CasADi's code generator: the same graph,
its derivatives included), compiles it with the system C compiler into a shared library
and loads it back (``casadi.external``). The library is cached under a key of the code,
the CasADi version and the compiler flags, so a second process pays nothing; it is
written under a unique temporary name and renamed into place, so concurrent runs never
load a half-written file. Without a C compiler (or when compiling fails) the function is
returned as it is: slower, same numbers.

Cache folder: ``$TURBOCTL_CACHE``, else ``$XDG_CACHE_HOME/turboctl``, else
``~/.cache/turboctl``; ``TURBOCTL_COMPILE=0`` turns compiling off.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from .cache import cache_folder

__all__ = ["compiled", "compiled_graph", "compiled_with_jacobian", "compiler_available",
           "evaluate", "cache_folder", "COMPILE_FLAGS", "JACOBIAN_FLAGS", "STATE_JACOBIAN_FLAGS"]

#: compiler flags of the cached libraries (part of the cache key); -O1: the coupled
#: transient step compiles in 10 s instead of 15 at -O2 and runs as fast (21x real time
#: either way, bench/bench_engine_transients.py), with the same numbers (no -ffast-math)
COMPILE_FLAGS = ("-O1", "-shared", "-fPIC")
#: optimization of a Jacobian's translation unit: ten times the code of its function and
#: called a few times per run (CVODES refactors rarely), so compile time matters more
#: than speed there (-O0: 4-5 s for the engine's, against 30 s at -O1)
JACOBIAN_FLAGS = ("-O0",)
#: the states-only Jacobian's (``only_input``): a fraction of the full one's code, so -O1
#: costs ~2 s more gcc on the engine and turboshaft and halves its evaluation, a third of
#: the turboshaft's CVODES time at -O0
STATE_JACOBIAN_FLAGS = ("-O1",)


def _compiler() -> str | None:
    if os.environ.get("TURBOCTL_COMPILE", "1") == "0":
        return None
    return shutil.which("gcc") or shutil.which("cc")


def compiler_available() -> bool:
    """A C compiler is found and compiling is not turned off (``TURBOCTL_COMPILE=0``)."""
    return _compiler() is not None


def _source(function: ca.Function) -> bytes:
    """The C code of ``function`` (generated into a temporary folder)."""
    name = function.name()
    with tempfile.TemporaryDirectory(prefix="turboctl-cg-") as tmp:
        # the generator writes into a folder it is given (no change of working folder)
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        gen.add(function)
        gen.generate(tmp + os.sep)
        return Path(tmp, f"{name}.c").read_bytes()


def _build(cc: str, library: Path, units: list[tuple[str, bytes, tuple[str, ...]]]) -> bool:
    """Compile ``units`` (file name, C source, optimization flags) into ``library``,
    written under a temporary name and renamed into place. False if compiling fails."""
    folder = library.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as build:
            objects = []
            for file_name, source, flags in units:
                c_file = Path(build, file_name)
                c_file.write_bytes(source)
                obj = c_file.with_suffix(".o")
                subprocess.run([cc, *flags, "-fPIC", "-c", "-o", str(obj), str(c_file)],
                               check=True, capture_output=True, timeout=900)
                objects.append(str(obj))
            out = Path(build, library.name)
            subprocess.run([cc, "-shared", "-o", str(out), *objects, "-lm"], check=True,
                           capture_output=True, timeout=300)
            os.replace(out, library)  # atomic: a reader sees no file or the whole one
    except (OSError, subprocess.SubprocessError):
        return False
    return True


@contextlib.contextmanager
def _building(library: Path):
    """Hold the build lock of ``library`` (a ``.lock`` file beside it, ``flock``): a
    process that finds another one building the same library waits for it and then loads
    the result instead of compiling it a second time (two report workers on a cold
    cache). Without a lock (no ``fcntl``, a folder that refuses it) it builds anyway."""
    try:
        import fcntl

        library.parent.mkdir(parents=True, exist_ok=True)
        handle = open(library.parent / f".{library.name}.lock", "a")  # noqa: SIM115
    except (ImportError, OSError):
        yield
        return
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX)
        except OSError:
            pass
        yield
    finally:
        handle.close()  # releases the lock


def _simplified(function: ca.Function) -> ca.Function:
    """An SX ``function`` with its common subexpressions merged (``casadi.cse``: the same
    operations, shared, so the same numbers from less code); others unchanged."""
    if not function.is_a("SXFunction"):
        return function
    ins = [function.sx_in(i) for i in range(function.n_in())]
    outs = [ca.cse(e) for e in function.call(ins)]
    return ca.Function(function.name(), ins, outs, function.name_in(), function.name_out())


def _one_input_jacobian(function: ca.Function, only: int) -> ca.Function:
    """``function.jacobian()`` with the blocks of every input but input ``only``
    structurally zero: the Jacobian of a function whose other inputs are declared not
    differentiable (``is_diff_in``), same inputs, outputs and names as CasADi's own."""
    ins = [function.sx_in(i) for i in range(function.n_in())]
    outs = function.call(ins)
    seeds = [ca.SX.sym(f"out_{function.name_out(j)}", ca.Sparsity(*function.size_out(j)))
             for j in range(function.n_out())]
    blocks, names = [], []
    for j, out in enumerate(outs):
        for i, arg in enumerate(ins):
            names.append(f"jac_{function.name_out(j)}_{function.name_in(i)}")
            blocks.append(ca.jacobian(out, arg) if i == only else
                          ca.SX(out.numel(), arg.numel()))
    return ca.Function(f"jac_{function.name()}", ins + seeds, [ca.cse(b) for b in blocks],
                       list(function.name_in()) + [f"out_{n}" for n in function.name_out()],
                       names)


def compiled_graph(function: ca.Function, *, jacobian: bool = False,
                   flags: tuple[str, ...] = ("-O1",),
                   only_input: int | None = None) -> ca.Function:
    """``function`` compiled to C (its common subexpressions merged first), with its
    Jacobian if asked, loaded from the disk cache; ``function`` itself when no compiler is
    available or compiling fails.

    The cache key is the function's serialization (not its generated code), so a process
    that finds the library pays neither the simplification nor the code generation. With
    ``jacobian`` the library also holds ``function.jacobian()`` (found by
    ``casadi.external`` under the name ``jac_<name>``), compiled with
    :data:`JACOBIAN_FLAGS` in its own translation unit: for the right-hand sides handed
    to CVODES, whose Newton iterations ask the Jacobian and whose steps the function.

    Parameters
    ----------
    function : casadi.Function
        An SX or MX function CasADi can generate code for.
    jacobian : bool
    flags : tuple of str
        The optimization flags of the function's translation unit (-O1: the engine's
        output graph compiles three times faster than at -O2, and runs about as fast).
    only_input : int, optional
        With ``jacobian``: only this input (the states) is differentiable, the others
        are declared not (``is_diff_in``; their Jacobian blocks are structurally zero).
        For right-hand sides handed to an integrator, which asks only ``d/dx``: the full
        Jacobian also carries ``d/dp`` of every parameter, 6-40x the work.

    Returns
    -------
    casadi.Function
        Same name, inputs and outputs, with the same derivatives.
    """
    cc = _compiler()
    if cc is None:
        return function
    name = function.name()
    if not jacobian:
        only_input = None
    jac_flags = JACOBIAN_FLAGS if only_input is None else STATE_JACOBIAN_FLAGS
    tag = " ".join((*flags, "jac", *jac_flags) if jacobian else flags)
    if only_input is not None:
        tag += f" only-input-{only_input}"
    key = hashlib.sha256(function.serialize().encode() + ca.__version__.encode()
                         + tag.encode()).hexdigest()[:20]
    library = cache_folder() / f"{name}-{'jac-' if jacobian else ''}{key}.so"
    if not library.exists():
        with _building(library):
            if not library.exists():  # not built meanwhile by the lock's holder
                simple = _simplified(function)
                units = [(f"{name}.c", _source(simple), tuple(flags))]
                if jacobian:
                    jac = (simple.jacobian() if only_input is None
                           else _one_input_jacobian(function, only_input))
                    units.append((f"jac_{name}.c", _source(jac), jac_flags))
                if not _build(cc, library, units):
                    return function
    if only_input is not None:
        return ca.external(name, str(library), {"is_diff_in": [
            i == only_input for i in range(function.n_in())]})
    return ca.external(name, str(library))


def compiled_with_jacobian(function: ca.Function, only_input: int | None = None
                           ) -> ca.Function:
    """:func:`compiled_graph` with the Jacobian (see there)."""
    return compiled_graph(function, jacobian=True, only_input=only_input)


def compiled(function: ca.Function) -> ca.Function:
    """``function`` compiled to C and loaded from the disk cache (or ``function`` itself
    when no compiler is available or compiling fails).

    Parameters
    ----------
    function : casadi.Function
        Any function CasADi can generate code for (SX and MX graphs, mapaccum, linear
        solvers ``qr``; not CVODES integrators).

    Returns
    -------
    casadi.Function
        Same name, inputs and outputs.
    """
    cc = _compiler()
    if cc is None:
        return function
    name = function.name()
    with tempfile.TemporaryDirectory(prefix="turboctl-cg-") as tmp:
        # the generator writes into a folder it is given (no change of working folder)
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        gen.add(function)
        gen.generate(tmp + os.sep)
        source = Path(tmp, f"{name}.c").read_bytes()
    key = hashlib.sha256(source + ca.__version__.encode() + " ".join(COMPILE_FLAGS).encode()
                         ).hexdigest()[:20]
    folder = cache_folder()
    library = folder / f"{name}-{key}.so"
    if not library.exists():
        with _building(library):
            if not library.exists() and not _compile_into(cc, folder, library, name,
                                                          source):
                return function
    return ca.external(name, str(library))


def _compile_into(cc: str, folder: Path, library: Path, name: str, source: bytes) -> bool:
    """Compile ``source`` into ``library`` (temporary name, then renamed into place);
    False if compiling fails."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as build:
            c_file = Path(build, f"{name}.c")
            c_file.write_bytes(source)
            out = Path(build, f"{name}.so")
            subprocess.run([cc, *COMPILE_FLAGS, "-o", str(out), str(c_file), "-lm"],
                           check=True, capture_output=True, timeout=600)
            os.replace(out, library)  # atomic: a reader sees no file or the whole one
    except (OSError, subprocess.SubprocessError):
        return False
    return True


def evaluate(function: ca.Function, args, stats: bool = False
             ) -> tuple[list[np.ndarray], dict]:
    """``function(*args)`` on numpy arrays through a ``casadi.FunctionBuffer``: no
    conversion to and from ``DM`` (which costs more than a compiled integration of
    thousands of output points).

    Parameters
    ----------
    function : casadi.Function
        With dense inputs and outputs.
    args : sequence
        One array per input (in order; None: zeros), each with the input's number of
        elements (a matrix input is read column by column, as CasADi stores it);
        otherwise (or with a sparse output) the ordinary call is made.
    stats : bool
        Return the evaluation's statistics (they cost a few milliseconds to collect).

    Returns
    -------
    outputs : list of ndarray
        One per output, shaped as the output (rows, columns).
    stats : dict
        The evaluation's statistics (``function.stats()`` of this call; empty unless
        asked).

    Raises
    ------
    RuntimeError
        The evaluation failed: the function is called once more the ordinary way, which
        raises CasADi's own message (an integrator's reason).
    """
    args = list(args) + [None] * (function.n_in() - len(args))
    arrays = [None if a is None else
              np.ascontiguousarray(np.asarray(a, dtype=float).ravel(order="F"))
              for a in args]
    if any(a is not None and a.size != function.nnz_in(i) for i, a in enumerate(arrays)) \
            or not all(function.sparsity_out(i).is_dense() for i in range(function.n_out())):
        # a broadcast input or a sparse output: CasADi's own call sorts it out
        res = function(*[ca.DM.zeros(function.sparsity_in(i)) if a is None else a
                         for i, a in enumerate(args)])
        res = res if isinstance(res, (list, tuple)) else [res]
        return [np.asarray(r, dtype=float).reshape(function.size_out(i))
                for i, r in enumerate(res)], {}
    buffer, run = function.buffer()
    for i, arr in enumerate(arrays):
        if arr is not None:
            buffer.set_arg(i, memoryview(arr))
    outs = []
    for i in range(function.n_out()):
        rows, cols = function.size_out(i)
        res = np.empty((cols, rows))  # column-major (rows, cols) seen through .T
        buffer.set_res(i, memoryview(res))
        outs.append(res)
    run()
    if buffer.ret() != 0:
        function(*[ca.DM.zeros(function.sparsity_in(i)) if a is None else
                   ca.DM(np.asarray(a, dtype=float).reshape(function.size_in(i), order="F"))
                   for i, a in enumerate(args)])
        raise RuntimeError(f"{function.name()}: evaluation failed")
    return [res.T for res in outs], (buffer.stats() if stats else {})
