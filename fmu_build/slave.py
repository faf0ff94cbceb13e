"""The co-simulation slave of the granular-rheology law: a pythonfmu ``Fmi2Slave``.

This file is the FMU's Python side. The build (:mod:`fmu_build.build`) copies it verbatim into the
FMU's private copy of the law, a package with a name unique to the build, as its module ``slave``;
the ``parameters.json`` file holds the default parameter values and a small entry module imports
the slave class. It imports nothing of this project at module level: :func:`load_law` imports the
law from its own package (the FMU's private copy, or ``constitutive`` in the library), so it
never touches (nor is shadowed by) a ``constitutive`` the host process may have imported itself.

Behaviour, in FMI terms:

* Inputs ``shear_rate`` [1/s], ``pressure`` [Pa], ``fluid_viscosity`` [Pa.s]; fixed parameters
  (the law's constants and grain properties); outputs (friction, stress, viscosity, the three
  dimensionless numbers, the regime code); calculated parameters ``delta_S`` and ``delta_D``.
* Outputs are evaluated in initialization mode whenever they are read (from the current inputs
  and parameters), again at ``fmi2ExitInitializationMode`` and at every ``fmi2DoStep`` from the
  inputs set before the step; a read after new inputs are set, before the next step, evaluates
  them too (the law is algebraic: direct feedthrough, as the ModelStructure declares).
* The law's parameters have variability ``fixed``: setting one after
  ``fmi2ExitInitializationMode`` is refused with an error message (the value is ignored).
* Calls out of order (``fmi2DoStep`` before ``fmi2ExitInitializationMode`` or after
  ``fmi2Terminate``, ...) are refused with an error message; on Linux the guard library in front of
  pythonfmu's wrapper (``fmu_build/pythonfmu_guard.c``) returns ``fmi2Error`` for them before they
  reach this class, which refuses them too (``fmi2Discard`` for a step) where there is no guard.
  Restoring an FMU state does not change the life-cycle state (the parameters stay fixed).
* pythonfmu lets a slave return a non-OK status only from ``fmi2DoStep`` (``fmi2Discard``); a
  problem found elsewhere (bad inputs at ``fmi2ExitInitializationMode``, misuse of a variable, a
  state blob that is not this FMU's) is logged as an error and the next ``fmi2DoStep`` is
  discarded if the inputs are still bad. A negative shear rate gives the law at ``|gdot|`` with the shear
  stress's sign reversed (mu, the viscosity and the numbers stay non-negative).
* Infinite values of the law (``Wi`` when ``Gamma = 0``, ``I`` and ``J`` at zero pressure, the
  viscosity at rest with a yield stress) are output as :data:`INFINITY_CAP` = 1e300.
* Bad inputs or parameters (NaN, infinite, negative where a sign is required, an unknown law) make
  ``fmi2DoStep`` return ``fmi2Discard``; the outputs keep their last valid values and an error
  message naming the variable and its value is logged. No Python exception leaves a method called
  by the native wrapper (it would turn into ``fmi2Fatal``).

pythonfmu's native wrapper prepends the resources folder to ``sys.path`` at every
``fmi2Instantiate``; :func:`_move_to_end_of_sys_path` undoes that. (Its other quirks are dealt with
in the entry module, see :data:`fmu_build.build.ENTRY_MODULE`.)
"""

from __future__ import annotations

import atexit
import ctypes
import importlib
import json
import math
import operator
import os
import sys
import threading
import types
from dataclasses import dataclass
from typing import Any

from pythonfmu import enums as fmi
from pythonfmu import variables as fmivar
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.fmi2slave import Fmi2Slave

#: Finite stand-in for an infinite law value (documented in the variables' descriptions).
INFINITY_CAP = 1e300
#: Name of the parameter file the build puts in the FMU's resources.
PARAMETER_FILE = "parameters.json"
#: The law's package in the library (the FMU ships a private copy under a name unique to the build).
LAW_PACKAGE = "constitutive"
#: FMI model identifier: the name of the FMU's shared library and of the slave class.
MODEL_IDENTIFIER = "GranularRheology"
#: Start values of the inputs when the parameter file does not set them.
START_SHEAR_RATE = 1.0  # [1/s]
START_PRESSURE = 1000.0  # [Pa]

_INF_NOTE = " (an infinite value is output as 1e300)"


@dataclass(frozen=True)
class Variable:
    """One FMU variable: what the model description declares about it."""

    name: str
    kind: str  #: "Real", "Integer" or "String"
    causality: str  #: FMI causality
    variability: str  #: FMI variability
    initial: str | None  #: FMI initial (None: not written, as for inputs)
    unit: str | None  #: unit name of the UnitDefinitions (Real only)
    description: str


#: Every variable of the FMU, in value-reference order (the value reference is the position).
VARIABLES: tuple[Variable, ...] = (
    Variable("shear_rate", "Real", "input", "continuous", None, "1/s",
             "Shear rate gdot; a negative value reverses the sign of the shear stress"),
    Variable("pressure", "Real", "input", "continuous", None, "Pa",
             "Confining pressure P >= 0"),
    Variable("fluid_viscosity", "Real", "input", "continuous", None, "Pa.s",
             "Interstitial fluid viscosity eta_f >= 0 (sets J; used by the suspension law)"),
    Variable("law", "String", "parameter", "fixed", "exact", None,
             "Law: 'dry' for mu(I, Wi) (eqmu3) or 'suspension' for mu(J, Wi) (eqReferee)"),
    Variable("mu1", "Real", "parameter", "fixed", "exact", "1",
             "Quasi-static friction coefficient mu1 = tan(delta_S)"),
    Variable("mu2", "Real", "parameter", "fixed", "exact", "1",
             "Dilute-limit friction coefficient mu2 = tan(delta_D) >= mu1"),
    Variable("I0", "Real", "parameter", "fixed", "exact", "1",
             "Inertial-number scale of the dry law (eqmu3)"),
    Variable("J0", "Real", "parameter", "fixed", "exact", "1",
             "Viscous-number scale of the suspension law (eqReferee)"),
    Variable("M", "Real", "parameter", "fixed", "exact", "1",
             "Weissenberg scale of the structural term"),
    Variable("Gamma", "Real", "parameter", "fixed", "exact", "1/s",
             "Structural relaxation rate (0: no relaxation, yield stress)"),
    Variable("grain_diameter", "Real", "parameter", "fixed", "exact", "m",
             "Grain diameter d"),
    Variable("grain_density", "Real", "parameter", "fixed", "exact", "kg/m3",
             "Grain material density rho_p"),
    Variable("mu", "Real", "output", "continuous", "calculated", "1",
             "Effective friction coefficient |tau|/P"),
    Variable("shear_stress", "Real", "output", "continuous", "calculated", "Pa",
             "Shear stress tau = mu P, with the sign of the shear rate"),
    Variable("effective_viscosity", "Real", "output", "continuous", "calculated", "Pa.s",
             "Effective viscosity |tau|/|gdot| (its gdot -> 0 limit at rest)" + _INF_NOTE),
    Variable("inertial_number", "Real", "output", "continuous", "calculated", "1",
             "Inertial number I = |gdot| d sqrt(rho_p/P)" + _INF_NOTE),
    Variable("viscous_number", "Real", "output", "continuous", "calculated", "1",
             "Viscous number J = eta_f |gdot|/P" + _INF_NOTE),
    Variable("weissenberg_number", "Real", "output", "continuous", "calculated", "1",
             "Weissenberg number Wi = |gdot|/Gamma" + _INF_NOTE),
    Variable("regime", "Integer", "output", "discrete", "calculated", None,
             "Flow regime of table tabReg: 0 at rest, 1-5 dry (Newtonian, strongly coupled, "
             "quasi-static, dense liquid, dilute liquid), 6-10 the same for suspensions"),
    Variable("delta_S", "Real", "calculatedParameter", "fixed", "calculated", "deg",
             "Static friction angle atan(mu1)"),
    Variable("delta_D", "Real", "calculatedParameter", "fixed", "calculated", "deg",
             "Dynamic friction angle atan(mu2)"),
)

INPUTS: tuple[str, ...] = tuple(v.name for v in VARIABLES if v.causality == "input")
PARAMETERS: tuple[str, ...] = tuple(v.name for v in VARIABLES if v.causality == "parameter")
OUTPUTS: tuple[str, ...] = tuple(v.name for v in VARIABLES if v.causality == "output")
_REAL_OUTPUTS = tuple(n for n in OUTPUTS if n != "regime")
_SETTABLE_ORDER = INPUTS + PARAMETERS
_real_outputs_of = operator.attrgetter(*_REAL_OUTPUTS)  # the LawState fields, in output order
_STRESS = _REAL_OUTPUTS.index("shear_stress")
_SETTABLE = frozenset(_SETTABLE_ORDER)
_settable_values = operator.attrgetter(*_SETTABLE_ORDER)  # a tuple of the current values
_parameter_values = operator.attrgetter(*PARAMETERS)
_input_values = operator.attrgetter(*INPUTS)
#: Variables stored as plain attributes: in step mode they are read directly (outputs are current
#: after every fmi2DoStep; only initialization mode evaluates on read).
_PLAIN = frozenset(INPUTS + PARAMETERS + OUTPUTS)
_FIXED = frozenset(PARAMETERS)  #: variability "fixed": settable only up to initialization
#: kind -> {value reference: name} of the variables a master may set.
_SETTABLE_BY_KIND: dict[str, dict[int, str]] = {
    kind: {vr: v.name for vr, v in enumerate(VARIABLES) if v.kind == kind and v.name in _SETTABLE}
    for kind in ("Real", "Integer", "String")
}
_TYPES = {"Real": fmivar.Real, "Integer": fmivar.Integer, "String": fmivar.String}


@dataclass(frozen=True)
class Law:
    """The law's modules, as loaded from one copy of the ``constitutive`` package."""

    model: types.ModuleType  #: ``constitutive.model``
    params: types.ModuleType  #: ``constitutive.params``


_LAW_LOCK = threading.Lock()
_LAW_CACHE: list[Law] = []  # one law per slave module (each build has its own package name)


def law_package() -> str:
    """Name of the package that holds the law this slave evaluates.

    In the FMU this file is the module ``slave`` of the FMU's private copy of the law, a package
    with a name unique to the build (see :mod:`fmu_build.build`), so the law is its sibling
    modules; imported from the library (``fmu_build.slave``) it is ``constitutive``.
    """
    # by name, not by the files beside this one: an FMU unpacked earlier in this process (the same
    # build, the same names) may have been deleted while its modules stay loaded
    if __package__ and __package__ != "fmu_build":
        return __package__
    return LAW_PACKAGE


def load_law() -> Law:
    """The law's ``model`` and ``params`` modules of :func:`law_package` (loaded once, under a lock).

    The FMU's copy has its own top-level name, so importing it neither reads nor writes the host's
    ``constitutive`` entries of ``sys.modules``; the import system and the lock make concurrent
    first instantiations (two threads) safe.
    """
    with _LAW_LOCK:
        if not _LAW_CACHE:
            package = law_package()
            model = importlib.import_module(package + ".model")
            params = importlib.import_module(package + ".params")
            _LAW_CACHE.append(Law(model, params))
        return _LAW_CACHE[0]


_WRAPPERS: set[str] = set()  # native wrappers (shared libraries) whose exit clean-up runs at exit


def _wrapper_library(resources: str | None) -> str | None:
    """Path of the FMU's native wrapper on Linux (``binaries/linux64/<model>.so``), else None."""
    if sys.platform != "linux" or not resources:
        return None
    return os.path.join(os.path.dirname(os.path.abspath(resources)), "binaries", "linux64",
                        MODEL_IDENTIFIER + ".so")


def contain_wrapper_exit(resources: str | None) -> None:
    """Make a Python host's exit run the wrapper's clean-up before C++ destroys its state.

    pythonfmu's Linux wrapper keeps its interpreter handle in a static ``std::shared_ptr``: at
    ``exit()`` the C++ exit handler destroys it, then the loader's ``_dl_fini`` runs the wrapper's
    ``finalizePythonInterpreter``, which resets the destroyed pointer again (a use-after-free of a
    128-byte block, a double free in some memory layouts: ``corrupted double-linked list``) unless
    the host unloaded the library first (fmi2FreeInstance, then dlclose). Calling
    ``finalizePythonInterpreter`` from a Python ``atexit`` handler releases it while it is intact;
    both later calls then see an empty pointer. Done only when the process's main thread finalizes
    Python (a Python host): in a native host the wrapper finalizes Python itself, from its thread.
    """
    path = _wrapper_library(resources)
    if path is None:
        return
    with _LAW_LOCK:
        if not _WRAPPERS:
            atexit.register(_finalize_wrappers)
        _WRAPPERS.add(path)


def _finalize_wrappers() -> None:
    if threading.get_native_id() != os.getpid():  # not the main thread: a native host's exit
        return
    for path in sorted(_WRAPPERS):
        try:  # RTLD_NOLOAD: only a library still loaded (not one the host has already unloaded)
            library = ctypes.CDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_NOW)
            library.finalizePythonInterpreter()
        except (OSError, AttributeError):
            continue


def _finite(value: float) -> float:
    """``value`` with +-inf replaced by +-:data:`INFINITY_CAP`."""
    if math.isinf(value):
        return math.copysign(INFINITY_CAP, value)
    return value


def _move_to_end_of_sys_path(path: str | None) -> None:
    """Keep one entry of ``path`` in ``sys.path``, last, so it shadows none of the host's packages.

    pythonfmu's wrapper prepends the resources folder at every ``fmi2Instantiate``: without this,
    ``sys.path`` grows by one entry per instance and the FMU's copies of ``pythonfmu`` and
    ``constitutive`` would take precedence over the host's for any later import.
    """
    if not path or path not in sys.path:
        return
    while path in sys.path:
        sys.path.remove(path)
    sys.path.append(path)


class GranularRheology(Fmi2Slave):
    """The three-time-scale granular rheology law as an FMI 2.0 co-simulation slave."""

    author = "granular-rheology developers"
    description = (
        "Granular rheology law mu(I, Wi) (dry) or mu(J, Wi) (suspension) of Coquand, Kranz & Sperl; "
        "SI units"
    )
    license = "BSD-3-Clause"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.01)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        _move_to_end_of_sys_path(self.resources)
        contain_wrapper_exit(self.resources)
        self._law = load_law()
        defaults = self._default_parameters()
        self._mode = "instantiated"
        self._params_key: tuple[Any, ...] | None = None
        self._evaluated_at: tuple[Any, ...] | None = None  # inputs and parameters of the outputs
        self._params_value: Any = None
        self._params_error = ""
        self.shear_rate = START_SHEAR_RATE
        self.pressure = START_PRESSURE
        self.fluid_viscosity = defaults.fluid_viscosity
        self._defaults = defaults
        for name in PARAMETERS:
            setattr(self, name, getattr(defaults, name))
        for name in _REAL_OUTPUTS:
            setattr(self, name, 0.0)
        self.regime = 0
        self._stale = True
        self._refresh()  # start values of the outputs: the law at the start inputs
        for var in VARIABLES:
            self._register(var)

    # -- setup -------------------------------------------------------------------------------
    def _default_parameters(self) -> Any:
        path = os.path.join(self.resources, PARAMETER_FILE) if self.resources else ""
        if path and os.path.isfile(path):
            return self._law.params.LawParameters.load(path)
        return self._law.params.GLASS_BEADS

    def _register(self, var: Variable) -> None:
        kwargs: dict[str, Any] = {
            "causality": fmi.Fmi2Causality[var.causality],
            "variability": fmi.Fmi2Variability[var.variability],
            "description": var.description,
        }
        if var.initial is not None:
            kwargs["initial"] = fmi.Fmi2Initial[var.initial]
        name = var.name
        if var.causality == "output":
            kwargs["getter"] = lambda: self._output(name)
        elif name == "delta_S":
            kwargs["getter"] = lambda: self._angle("mu1")
        elif name == "delta_D":
            kwargs["getter"] = lambda: self._angle("mu2")
        self.register_variable(_TYPES[var.kind](name, **kwargs))

    # -- the law -------------------------------------------------------------------------------
    def _parameters(self) -> Any:
        """The current parameters as a ``LawParameters`` (None, with ``_params_error``, if invalid)."""
        key = _parameter_values(self)
        if key != self._params_key:
            self._params_key = key
            try:
                values = {n: getattr(self, n) for n in PARAMETERS}
                self._params_value = self._defaults.replace(**values)
                self._params_error = ""
            except (TypeError, ValueError) as exc:
                self._params_value = None
                self._params_error = f"invalid parameter: {exc}"
        return self._params_value

    def _evaluate(self) -> dict[str, float] | str:
        """The outputs at the current inputs, or the message explaining why there are none."""
        g, p, eta = _input_values(self)
        if not math.isfinite(g):  # checked here: the law sees |g| and would report |g|
            return f"input shear_rate must be finite, got {g!r} 1/s"
        params = self._parameters()
        if params is None:
            return self._params_error
        try:  # the law validates pressure and fluid_viscosity and names the bad one
            state, cell = self._law.model.evaluate_point_with_regime(params, abs(g), p, eta)
        except ValueError as exc:
            return f"input {exc}"
        values = [float(v) for v in _real_outputs_of(state)]
        if g < 0.0:
            values[_STRESS] = -values[_STRESS]
        if any(v != v for v in values):  # NaN
            bad = [n for n, v in zip(_REAL_OUTPUTS, values, strict=True) if math.isnan(v)]
            return (
                f"the law gives NaN for {', '.join(bad)} at shear_rate={g!r} 1/s, pressure={p!r} Pa, "
                f"fluid_viscosity={eta!r} Pa.s"
            )
        outputs = dict(zip(_REAL_OUTPUTS, map(_finite, values), strict=True))
        outputs["regime"] = int(cell)
        return outputs

    def _refresh(self) -> bool:
        """Evaluate the law and store the outputs; on failure keep them and log why. True if OK.

        The law is stateless: when the inputs and parameters are those of the current outputs (inputs
        held over several steps), the outputs are kept as they are.
        """
        at = _settable_values(self)
        if at == self._evaluated_at:
            self._stale = False
            return True
        try:
            result = self._evaluate()
        except Exception as exc:  # noqa: BLE001 - nothing may reach the native wrapper
            result = f"evaluation failed: {type(exc).__name__}: {exc}"
        self._stale = False
        if isinstance(result, str):
            self.log(result + "; the outputs keep their last valid values", fmi.Fmi2Status.error)
            return False
        for name, value in result.items():
            setattr(self, name, value)
        self._evaluated_at = at
        return True

    def _output(self, name: str) -> float | int:
        if self._stale and self._mode == "initialization":
            self._refresh()
        return getattr(self, name)

    def _angle(self, name: str) -> float:
        value = getattr(self, name)
        try:
            return math.degrees(math.atan(float(value)))
        except (TypeError, ValueError):
            return 0.0

    # -- FMI life cycle ------------------------------------------------------------------------
    def _out_of_order(self, call: str, allowed: str) -> None:
        self.log(
            f"{call} called in the {self._mode} state; FMI 2.0 allows it only {allowed}; the call is ignored",
            fmi.Fmi2Status.error,
        )

    def enter_initialization_mode(self) -> None:
        if self._mode != "instantiated":
            self._out_of_order("fmi2EnterInitializationMode", "after fmi2Instantiate or fmi2Reset")
            return
        self._mode = "initialization"
        self._stale = True

    def exit_initialization_mode(self) -> None:
        if self._mode != "initialization":
            self._out_of_order("fmi2ExitInitializationMode", "in initialization mode")
            return
        self._refresh()
        self._mode = "step"

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._mode != "step":
            # pythonfmu's wrapper turns False into fmi2Discard: the nearest to fmi2Error it can return
            self._out_of_order(
                "fmi2DoStep", "after fmi2ExitInitializationMode and before fmi2Terminate (step mode)"
            )
            return False
        return self._refresh()

    def terminate(self) -> None:
        if self._mode not in ("initialization", "step"):  # as the guard (fmu_build/pythonfmu_guard.c)
            self._out_of_order("fmi2Terminate", "in initialization or step mode")
            return
        self._mode = "terminated"

    # -- variable access: log misuse instead of raising (an exception would be fmi2Fatal) ------
    def _set(self, kind: str, vrs: list[int], values: list[Any]) -> None:
        try:
            settable = _SETTABLE_BY_KIND.get(kind, {})
            for vr, value in zip(vrs, values, strict=True):
                name = settable.get(vr)
                if self._mode == "terminated":
                    self.log(f"set{kind} after fmi2Terminate is not allowed (FMI 2.0); the value "
                             f"{value!r} for value reference {vr} is ignored", fmi.Fmi2Status.error)
                    continue
                if name is not None and self._mode == "step" and name in _FIXED:
                    self.log(
                        f"parameter {name} is fixed: it can be set only before "
                        f"fmi2ExitInitializationMode (FMI 2.0); the value {value!r} is ignored",
                        fmi.Fmi2Status.error,
                    )
                    continue
                if name is not None:
                    setattr(self, name, value)
                    self._stale = True
                    continue
                var = VARIABLES[vr] if 0 <= vr < len(VARIABLES) else None
                if var is None or var.kind != kind:
                    self.log(f"no {kind} variable with value reference {vr}", fmi.Fmi2Status.error)
                else:
                    self.log(f"variable {var.name} ({var.causality}) cannot be set", fmi.Fmi2Status.error)
        except Exception as exc:  # noqa: BLE001
            self.log(f"set{kind} failed: {type(exc).__name__}: {exc}", fmi.Fmi2Status.error)

    def _get(self, kind: str, vrs: list[int], default: Any) -> list[Any]:
        if self._stale and self._mode == "step":
            # inputs set since the last step: the law is algebraic (direct feedthrough, as the
            # ModelStructure declares), so the outputs follow the inputs at once
            self._refresh()
        out = []
        for vr in vrs:
            var = VARIABLES[vr] if 0 <= vr < len(VARIABLES) else None
            if var is None or var.kind != kind:
                self.log(f"no {kind} variable with value reference {vr}", fmi.Fmi2Status.error)
                out.append(default)
                continue
            try:
                if self._mode == "step" and var.name in _PLAIN:  # the per-step path
                    out.append(type(default)(getattr(self, var.name)))
                else:
                    out.append(type(default)(self.vars[vr].getter()))
            except Exception as exc:  # noqa: BLE001
                self.log(f"get{kind} of {var.name} failed: {exc}", fmi.Fmi2Status.error)
                out.append(default)
        return out

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        self._set("Real", vrs, values)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._set("Integer", vrs, values)

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        self._set("String", vrs, values)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._set("Boolean", vrs, values)

    def get_real(self, vrs: list[int]) -> list[float]:
        return self._get("Real", vrs, 0.0)

    def get_integer(self, vrs: list[int]) -> list[int]:
        return self._get("Integer", vrs, 0)

    def get_string(self, vrs: list[int]) -> list[str]:
        return self._get("String", vrs, "")

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self._get("Boolean", vrs, False)

    # -- FMU state -------------------------------------------------------------------------------
    def _get_fmu_state(self) -> dict[str, Any]:
        names = INPUTS + PARAMETERS + OUTPUTS
        return {"mode": self._mode, "stale": self._stale, "values": {n: getattr(self, n) for n in names}}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        try:
            values = state["values"]
            for name in INPUTS + PARAMETERS + OUTPUTS:
                setattr(self, name, values[name])
            # the life-cycle state is the instance's, not the FMU state's: restoring a state taken
            # in initialization mode must not make the fixed parameters settable again
            self._stale = bool(state["stale"]) or state.get("mode") != self._mode
            self._evaluated_at = None
        except Exception as exc:  # noqa: BLE001
            self.log(f"fmi2SetFMUstate: not a state of this FMU ({exc!r})", fmi.Fmi2Status.error)

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        return json.dumps(state).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        try:
            return json.loads(state.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            return {}
