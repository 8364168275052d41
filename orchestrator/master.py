"""The fixed-step master: check, order, initialise, step, record, guard.

What is held over a communication step ``[t_k, t_k + h]`` (Gauss–Seidel):

1. Units whose outputs do not depend on their inputs within a step (their
   model description says ``dependencies=""``; here the plant) show their
   state at ``t_k``.
2. The other units are visited in an order where every unit comes after the
   units it reads (derived from the connections): each gets its inputs from
   values of ``t_k``, its outputs are read at once (a feed-through unit
   computes them from the inputs just set: a sampled block with no
   computation delay), then it steps, which commits its memory.
3. The units of step 1 are stepped last with their inputs held constant
   (zero-order hold: the plant integrates with ``tau_k`` fixed) and show
   their state at ``t_{k+1}``.

The recorded row of ``t_k`` holds the outputs of step 1 and 2. In Jacobi
mode every unit reads the values shown at the start of the step and is
stepped, and what it shows afterwards is what the others read at the next
step (as in tools that only do Jacobi, libcosim among them). Time is
``k * h`` with ``k`` an integer step count.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from operator import itemgetter
from typing import Callable

from .errors import DivergenceError, OrchestratorError, UnitError, WiringError
from .system import SystemSpec
from .units import ENGINES, Description, Unit, read_description


@dataclass
class RunResult:
    """What a run produced.

    Attributes
    ----------
    names : list of str
        ``time`` then ``unit.variable`` for every output of every unit.
    rows : list of list of float
        One row per recorded sample (Booleans and Integers as floats).
    step : float
        Communication step (s).
    steps : int
        Communication steps taken.
    completed : bool
        True when the run ended at its stop condition or stop time.
    stopped_by : str
        ``stop_when``, ``stop_time`` or ``error``.
    error : str
        For ``stopped_by = "error"``: ``divergence`` (a non-finite or guarded
        output), ``unit`` (a unit's step failed) or ``interrupted`` (Ctrl-C);
        empty otherwise.
    message : str
        Why the run stopped early (empty when completed).
    wall_time_s : float
        Wall-clock time of the stepping loop (s).
    order : list of str
        The units in the order they were stepped.
    """

    names: list[str]
    rows: list[list[float]]
    step: float
    steps: int = 0
    completed: bool = False
    stopped_by: str = ""
    error: str = ""
    message: str = ""
    wall_time_s: float = 0.0
    order: list[str] = field(default_factory=list)

    def column(self, name: str) -> list[float]:
        """All recorded values of one column."""
        k = self.names.index(name)
        return [row[k] for row in self.rows]


def check_wiring(system: SystemSpec, descriptions: dict[str, Description]) -> None:
    """Check every connection, parameter, guard and the stop condition against the FMUs.

    Raises
    ------
    WiringError
        With one line per mistake.
    """
    problems: list[str] = []
    sources: dict[tuple[str, str], str] = {}
    for c in system.connections:
        ok = True
        for unit, var in ((c.src_unit, c.src_var), (c.dst_unit, c.dst_var)):
            desc = descriptions.get(unit)
            if desc is None:
                problems.append(f"{c}: no unit named {unit!r}")
                ok = False
            elif var not in desc.variables:
                problems.append(f"{c}: unit {unit} has no variable {var!r}")
                ok = False
        if not ok:
            continue
        src = descriptions[c.src_unit].variables[c.src_var]
        dst = descriptions[c.dst_unit].variables[c.dst_var]
        if src.causality != "output":
            problems.append(f"{c}: {c.src_unit}.{c.src_var} is an {src.causality}, not an output")
        if dst.causality != "input":
            problems.append(f"{c}: {c.dst_unit}.{c.dst_var} is an {dst.causality}, not an input")
        if src.type != "Real" or dst.type != "Real":
            problems.append(f"{c}: only Real variables can be connected ({src.type} -> {dst.type})")
        key = (c.dst_unit, c.dst_var)
        if key in sources:
            problems.append(f"{c}: {c.dst_unit}.{c.dst_var} already has a source ({sources[key]})")
        sources[key] = str(c)
    for spec in system.units:
        desc = descriptions[spec.name]
        for name in spec.parameters:
            var = desc.variables.get(name)
            if var is None:
                problems.append(f"units.{spec.name}.parameters.{name}: unit {spec.name} has no variable {name!r}")
            elif var.causality not in ("parameter", "input"):
                problems.append(f"units.{spec.name}.parameters.{name}: {name} is an {var.causality}, it cannot be set")
            elif var.causality == "input" and (spec.name, name) in sources:
                problems.append(f"units.{spec.name}.parameters.{name}: input is both connected and given a value")
        for var in desc.inputs():
            if (spec.name, var.name) not in sources and var.name not in spec.parameters:
                problems.append(f"{spec.name}.{var.name}: input is neither connected nor given a value")
    refs = [("stop_when", ref) for ref in system.stop_when] + [("guards", (g.unit, g.variable)) for g in system.guards]
    for what, ref in refs:
        unit, var = ref
        desc = descriptions.get(unit)
        if desc is None or var not in desc.variables:
            problems.append(f"{what}: {unit}.{var} does not exist")
        elif desc.variables[var].causality != "output":
            problems.append(f"{what}: {unit}.{var} is not an output")
        elif what == "stop_when" and desc.variables[var].type != "Boolean":
            problems.append(f"stop_when: {unit}.{var} is not a Boolean output")
    if problems:
        raise WiringError(problems)


def has_feedthrough(desc: Description) -> bool:
    """True if any output depends on an input within a step (unknown dependencies count)."""
    if not desc.inputs():
        return False
    return any(deps is None or len(deps) > 0 for deps in desc.dependencies.values())


def order_units(system: SystemSpec, descriptions: dict[str, Description]) -> list[str]:
    """Gauss–Seidel order: feed-through units topologically sorted, then the state units.

    Raises
    ------
    WiringError
        On an algebraic loop among feed-through units.
    """
    names = [u.name for u in system.units]
    through = [n for n in names if has_feedthrough(descriptions[n])]
    edges: dict[str, set[str]] = {n: set() for n in through}
    for c in system.connections:
        if c.src_unit in edges and c.dst_unit in edges:
            deps = descriptions[c.src_unit].dependencies.get(c.src_var)
            if deps is None or deps:
                edges[c.dst_unit].add(c.src_unit)
    ordered: list[str] = []
    pending = list(through)
    while pending:
        ready = [n for n in pending if edges[n] <= set(ordered)]
        if not ready:
            raise WiringError([f"algebraic loop through units {', '.join(pending)}"])
        ordered.append(ready[0])
        pending.remove(ready[0])
    return ordered + [n for n in names if n not in through]


@dataclass
class _Wired:
    unit: Unit
    feedthrough: bool
    in_vrs: list[int]
    in_src: list[tuple[int, int]]  # (unit index in order, position in its real outputs)
    out_real: list[int]
    out_int: list[int]
    out_bool: list[int]
    # Accessors bound to the lists above (made once, after instantiation).
    set_inputs: Callable | None = None
    get_outputs: Callable | None = None
    get_int: Callable | None = None
    get_bool: Callable | None = None

    def bind(self) -> None:
        self.set_inputs = self.unit.real_setter(self.in_vrs) if self.in_vrs else None
        self.get_outputs = self.unit.real_getter(self.out_real)
        self.get_int = self.unit.integer_getter(self.out_int) if self.out_int else None
        self.get_bool = self.unit.boolean_getter(self.out_bool) if self.out_bool else None


def _check_values(name: str, names: list[str], values, t: float, guards: list[tuple[int, float]]) -> None:
    total = sum(values)
    if total - total != 0.0:  # some value is NaN or infinite (or the sum overflowed)
        for var, v in zip(names, values):
            if not math.isfinite(v):
                raise DivergenceError(t, name, var, v, "not finite")
        raise DivergenceError(t, name, names[0], total, "outputs overflow")
    for pos, limit in guards:
        if abs(values[pos]) > limit:
            raise DivergenceError(t, name, names[pos], values[pos], f"beyond the guard |value| <= {limit:g}")


def run(
    system: SystemSpec,
    engine: str = "fmu",
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Simulate a system.

    Parameters
    ----------
    system : SystemSpec
        The system description.
    engine : {"fmu", "direct"}
        Drive the FMUs through fmpy's FMI API, or run their Python classes in-process.
    progress : callable, optional
        Called with the fraction of the stop time reached, now and then.

    Returns
    -------
    RunResult
        Recorded outputs. A run stopped by a failing unit or by divergence
        keeps what it recorded, with ``completed = False`` and a message.

    Raises
    ------
    OrchestratorError
        Before any step: missing FMU, wiring mistakes, failed instantiation or
        initialisation.
    """
    if engine not in ENGINES:
        raise OrchestratorError(f"engine {engine!r}: must be one of {', '.join(ENGINES)}")
    descriptions = {u.name: read_description(u.fmu, u.name) for u in system.units}
    check_wiring(system, descriptions)
    order = order_units(system, descriptions)
    units: dict[str, Unit] = {}
    try:
        wired = _instantiate(system, engine, descriptions, order, units)
        out, extra = _initialise(system, wired)
    except OrchestratorError:
        for u in units.values():
            u.close()
        raise
    layout = _Layout.of(system, descriptions, order, wired)
    result = RunResult(names=layout.names, rows=[], step=system.step, order=order)
    t0 = _time.perf_counter()
    stop = _Interrupt()
    try:
        with stop:
            _step(system, wired, layout, out, extra, result, progress, stop)
    except (UnitError, DivergenceError) as err:
        result.completed, result.stopped_by, result.message = False, "error", str(err)
        result.error = "divergence" if isinstance(err, DivergenceError) else "unit"
    finally:
        result.wall_time_s = _time.perf_counter() - t0
        for u in units.values():
            u.close()
    if stop.requested:
        t = result.steps * system.step
        result.completed, result.stopped_by, result.error = False, "error", "interrupted"
        result.message = f"interrupted by the user at t = {t:.3f} s ({result.steps} steps recorded)"
    return result


class _Interrupt:
    """While a run steps (in the main thread), Ctrl-C (SIGINT) asks it to stop after the step in
    progress instead of raising inside a unit: the run keeps what it recorded."""

    def __init__(self) -> None:
        self.requested = False
        self._previous = None

    def __enter__(self) -> "_Interrupt":
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._request)
        return self

    def _request(self, _signum, _frame) -> None:
        self.requested = True

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            import signal

            signal.signal(signal.SIGINT, self._previous)


def check_units(system: SystemSpec, engine: str = "fmu") -> None:
    """Instantiate every unit, set its parameters and initialise it, then close it: the checks the
    units make of every value a run would give them, without running.

    Raises
    ------
    OrchestratorError
        Missing FMU, wiring mistakes, a refused parameter or a failed initialisation (the unit's
        message).
    """
    if engine not in ENGINES:
        raise OrchestratorError(f"engine {engine!r}: must be one of {', '.join(ENGINES)}")
    descriptions = {u.name: read_description(u.fmu, u.name) for u in system.units}
    check_wiring(system, descriptions)
    order = order_units(system, descriptions)
    units: dict[str, Unit] = {}
    try:
        _initialise(system, _instantiate(system, engine, descriptions, order, units))
    finally:
        for u in units.values():
            u.close()


def _instantiate(
    system: SystemSpec, engine: str, descriptions: dict[str, Description], order: list[str], units: dict[str, Unit]
) -> list[_Wired]:
    """Instantiate the units in order (into ``units``, so that a failure can close them), set their
    parameters, and wire them."""
    specs = {u.name: u for u in system.units}
    for name in order:
        units[name] = ENGINES[engine](name, specs[name].fmu, descriptions[name])
        units[name].instantiate()
        units[name].set_parameters(specs[name].parameters)
    wired = _wire(system, descriptions, order, units, {name: k for k, name in enumerate(order)})
    for w in wired:
        w.bind()
    return wired


def _initialise(system: SystemSpec, wired: list[_Wired]) -> tuple[list[list[float]], list[list[float]]]:
    """Initialise the units; returns their real outputs and their integer/Boolean outputs at t = 0.

    State units first (their outputs need no inputs), then the others in order, each with its
    inputs set from units already initialised.
    """
    out = [[0.0] * len(w.out_real) for w in wired]
    extra = [[0.0] * (len(w.out_int) + len(w.out_bool)) for w in wired]
    init_order = [k for k, w in enumerate(wired) if not w.feedthrough] + [
        k for k, w in enumerate(wired) if w.feedthrough
    ]
    done_init: set[int] = set()
    for k in init_order:
        w = wired[k]
        known = [(vr, src) for vr, src in zip(w.in_vrs, w.in_src) if src[0] in done_init]
        if known:
            w.unit.set_real([vr for vr, _ in known], [out[s][p] for _, (s, p) in known])
        w.unit.initialize(0.0, system.stop_time)
        out[k] = list(w.unit.get_real(w.out_real))
        extra[k] = _discrete(w)
        done_init.add(k)
    return out, extra


@dataclass(frozen=True)
class _Layout:
    """Where things are in a recorded row, and what is checked after each unit's step.

    ``names``: the row's columns; ``record``: ``(unit index in order, feedthrough)`` per unit in
    the system's order; ``checks``: per unit in order, its name, its real outputs' names, its
    guards ``(position, bound)`` and whether it is a state unit; ``stop_cols``: the columns of
    the stop conditions.
    """

    names: list[str]
    record: list[tuple[int, bool]]
    checks: list[tuple[str, list[str], list[tuple[int, float]], bool]]
    stop_cols: list[int]

    @classmethod
    def of(
        cls, system: SystemSpec, descriptions: dict[str, Description], order: list[str], wired: list[_Wired]
    ) -> "_Layout":
        index = {name: k for k, name in enumerate(order)}
        names = ["time"]
        for name in (u.name for u in system.units):
            w = wired[index[name]]
            by_vr = {v.vr: v.name for v in descriptions[name].variables.values()}
            names += [f"{name}.{by_vr[vr]}" for vr in w.out_real + w.out_int + w.out_bool]
        out_names = []
        for w, name in zip(wired, order):
            by_vr = {v.vr: v.name for v in descriptions[name].variables.values()}
            out_names.append([by_vr[vr] for vr in w.out_real])
        guard_map: dict[int, list[tuple[int, float]]] = {j: [] for j in range(len(wired))}
        for g in system.guards:
            j = index[g.unit]
            if g.variable in out_names[j]:
                guard_map[j].append((out_names[j].index(g.variable), g.abs_max))
        # Stop conditions are read from the recorded row: a state unit's value there is the one of
        # t_k (its state when the row's step began), so the row that shows the condition is kept.
        stop_cols = [names.index(f"{su}.{sv}") for su, sv in system.stop_when]
        record = [(index[u.name], wired[index[u.name]].feedthrough) for u in system.units]
        checks = [(order[j], out_names[j], guard_map[j], not w.feedthrough) for j, w in enumerate(wired)]
        return cls(names, record, checks, stop_cols)


def _step(
    system: SystemSpec,
    wired: list[_Wired],
    layout: _Layout,
    out: list[list[float]],
    extra: list[list[float]],
    result: RunResult,
    progress: Callable[[float], None] | None,
    stop: "_Interrupt | None" = None,
) -> None:
    """The master loop: step every unit at each communication point and record a row, until a stop
    condition holds or the stop time is reached (``result`` is filled in place)."""
    h = system.step
    n_steps = int(math.floor(system.stop_time / h + 1e-9))
    jacobi = system.mode == "jacobi"
    record, checks, stop_cols = layout.record, layout.checks, layout.stop_cols
    # Per unit in order, what the loop calls, bound once: its input gatherer and setter, step,
    # output getter and discrete reader, what its outputs are checked against, and whether its
    # outputs are read after its step (a state unit, or every unit under Jacobi).
    plan = []
    for j, w in enumerate(wired):
        name, var_names, guards, is_state = checks[j]
        plan.append(
            (
                j,
                _gatherer(w.in_src),
                w.set_inputs,
                w.unit.do_step,
                w.get_outputs,
                _discrete_reader(w),
                name,
                var_names,
                guards,
                is_state or jacobi,
            )
        )
    rows = result.rows
    k = 0
    while True:
        t = k * h
        src = [list(o) for o in out] if jacobi else out
        held_out, held_extra = list(out), list(extra)  # the values of t_k, before any unit steps
        for j, gather, set_inputs, do_step, get_outputs, discrete, name, var_names, guards, after in plan:
            if set_inputs is not None:
                set_inputs(gather(src))
            if after:
                # A state unit's outputs after its step are its state at t_k+1; under Jacobi
                # every unit publishes what it shows after its step, for the next one.
                do_step(t, h)
                values = get_outputs()
                _check_values(name, var_names, values, t + h, guards)
                if discrete is not None:
                    extra[j] = discrete()
            else:
                # Gauss-Seidel, feed-through: the outputs of t_k from the inputs just set,
                # then the step that commits the unit's memory.
                values = get_outputs()
                _check_values(name, var_names, values, t, guards)
                if discrete is not None:
                    extra[j] = discrete()
                do_step(t, h)
            out[j] = values
        row = [t]
        if jacobi:
            for j, _ in record:
                row += src[j]
                row += held_extra[j]
        else:
            for j, through in record:
                if through:
                    row += out[j]
                    row += extra[j]
                else:
                    row += held_out[j]
                    row += held_extra[j]
        rows.append(row)
        k += 1
        result.steps = k
        for c in stop_cols:
            if row[c]:
                result.completed, result.stopped_by = True, "stop_when"
                return
        if k >= n_steps:
            result.completed, result.stopped_by = True, "stop_time"
            return
        if stop is not None and stop.requested:
            return
        if progress is not None and k % 250 == 0:
            progress(k / n_steps)


def _gatherer(in_src: list[tuple[int, int]]) -> Callable | None:
    """``src -> inputs``: a unit's input values from the real outputs of every unit (``src[unit]
    [position]`` for each ``(unit, position)`` of ``in_src``), with one item getter per run of
    inputs from the same unit; None for a unit without inputs."""
    if not in_src:
        return None
    runs: list[tuple[int, list[int]]] = []
    for unit, pos in in_src:
        if runs and runs[-1][0] == unit:
            runs[-1][1].append(pos)
        else:
            runs.append((unit, [pos]))
    getters = [
        (unit, itemgetter(*pos) if len(pos) > 1 else (lambda values, p=pos[0]: (values[p],))) for unit, pos in runs
    ]
    if len(getters) == 1:
        ((u0, g0),) = getters
        return lambda src: g0(src[u0])
    if len(getters) == 2:
        (u0, g0), (u1, g1) = getters
        return lambda src: g0(src[u0]) + g1(src[u1])
    return lambda src: [v for unit, g in getters for v in g(src[unit])]


def _discrete_reader(w: _Wired) -> Callable[[], list[float]] | None:
    """``() -> values``: a unit's Integer then Boolean outputs as floats (Booleans 0 or 1); None for
    a unit without them."""
    get_int, get_bool = w.get_int, w.get_bool
    if get_int is None and get_bool is None:
        return None
    if get_bool is None:
        return lambda: [float(v) for v in get_int()]
    if get_int is None:
        return lambda: [1.0 if v else 0.0 for v in get_bool()]
    return lambda: [float(v) for v in get_int()] + [1.0 if v else 0.0 for v in get_bool()]


def _discrete(w: _Wired) -> list[float]:
    reader = _discrete_reader(w)
    return reader() if reader is not None else []


def _wire(system, descriptions, order, units, index) -> list[_Wired]:
    wired = []
    real_pos: dict[str, dict[str, int]] = {}
    for name in order:
        outs = [v for v in descriptions[name].outputs() if v.type == "Real"]
        real_pos[name] = {v.name: k for k, v in enumerate(outs)}
    for name in order:
        desc = descriptions[name]
        in_vrs, in_src = [], []
        for c in system.connections:
            if c.dst_unit == name:
                in_vrs.append(desc.variables[c.dst_var].vr)
                in_src.append((index[c.src_unit], real_pos[c.src_unit][c.src_var]))
        outs = desc.outputs()
        wired.append(
            _Wired(
                unit=units[name],
                feedthrough=has_feedthrough(desc),
                in_vrs=in_vrs,
                in_src=in_src,
                out_real=[v.vr for v in outs if v.type == "Real"],
                out_int=[v.vr for v in outs if v.type == "Integer"],
                out_bool=[v.vr for v in outs if v.type == "Boolean"],
            )
        )
    return wired
