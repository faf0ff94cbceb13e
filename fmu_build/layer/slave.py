"""The co-simulation slave of the flowing layer: a pythonfmu ``Fmi2Slave`` around :mod:`.engine`.

The build (:mod:`fmu_build.layer.build`) copies this file verbatim into the FMU's private
package (a name unique to the build, ``granular_layer_<digest>``) as its module ``slave``, beside
``engine`` (:mod:`fmu_build.layer.engine`) and the modules of ``constitutive`` and ``continuum``
the engine needs, all with their imports renamed into the package; ``parameters.json`` (the law)
and ``layer.json`` (the default settings) are in the resources. It imports nothing of this project
at module level: :func:`load_engine` imports the engine of its own package, so it never touches
(nor is shadowed by) a ``constitutive`` or ``continuum`` the host process has imported itself.

Behaviour, in FMI terms:

* Input ``slope`` [deg], held over each communication step (zero-order hold); parameters
  (variability ``fixed``) the law, the depth, the mesh, the solver tolerance and substeps and
  the initial state; outputs the velocities, the flux, the basal stress, the largest inertial
  number and the ``flow_state`` code; calculated parameters ``delta_S`` and ``delta_D``.
* The outputs are states of the layer: setting ``slope`` changes them only through the next
  ``fmi2DoStep`` (no direct feedthrough; the ModelStructure says so). In initialization mode
  they are those of the initial state (rest, or the steady profile at the start slope).
* ``fmi2DoStep`` advances the layer from its own time by the step size with its own substeps
  (:mod:`.engine`). A bad slope (NaN, infinite, outside (-90, 90) deg), a failed substep or
  invalid parameters make it return ``fmi2Discard`` with the state unchanged and an error message
  naming the variable and value. A runaway above delta_D is not an error: the layer keeps
  stepping and its ``flow_state`` says ``accelerating``.
* ``fmi2GetFMUstate``/``fmi2SetFMUstate`` and their serialization hold the full solver state (the
  last three velocity fields, the substep sizes, the controller's next substep, the flow-state
  record), the inputs, parameters and outputs: a master can roll a step back, or continue a
  serialized state in a new instance. ``fmi2Reset`` returns to the state after instantiation.
* No Python exception leaves a method called by pythonfmu's native wrapper (it would turn into
  ``fmi2Fatal``): misuse is logged as an error.
"""

from __future__ import annotations

import importlib
import json
import math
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

#: Files the build puts in the FMU's resources, and the packages it ships in the private package.
PARAMETER_FILE = "parameters.json"
SETTINGS_FILE = "layer.json"
PACKAGES = ("constitutive", "continuum")
#: The package of this module in the library (in the FMU it is the build's private package).
LIBRARY_PACKAGE = "fmu_build.layer"
#: Start value of the slope when the build does not set one [deg].
START_SLOPE = 25.0


@dataclass(frozen=True)
class Variable:
    """One FMU variable: what the model description declares about it (as in fmu_build.slave)."""

    name: str
    kind: str  #: "Real", "Integer" or "String"
    causality: str
    variability: str
    initial: str | None
    unit: str | None
    description: str


def _par(name: str, kind: str, unit: str | None, description: str) -> Variable:
    return Variable(name, kind, "parameter", "fixed", "exact", unit, description)


def _out(name: str, kind: str, unit: str | None, description: str) -> Variable:
    variability = "discrete" if kind == "Integer" else "continuous"
    return Variable(name, kind, "output", variability, "calculated", unit, description)


#: Law parameters of the FMU (fields of ``LawParameters``).
LAW_PARAMETERS: tuple[str, ...] = (
    "law", "mu1", "mu2", "I0", "J0", "M", "Gamma", "grain_diameter", "grain_density",
    "packing_fraction", "fluid_density", "fluid_viscosity",
)
#: Layer parameters of the FMU (fields of ``engine.LayerSettings``).
LAYER_PARAMETERS: tuple[str, ...] = (
    "depth", "n_elements", "order", "tolerance", "max_substep", "fixed_substep", "initial",
)

#: Every variable of the FMU, in value-reference order (the value reference is the position).
VARIABLES: tuple[Variable, ...] = (
    Variable("slope", "Real", "input", "continuous", None, "deg",
             "Slope angle zeta of the plane in (-90, 90) deg, held over each communication step"),
    _par("law", "String", None, "Law: 'dry' for mu(I, Wi) (eqmu3) or 'suspension' for mu(J, Wi) (eqReferee)"),
    _par("mu1", "Real", "1", "Quasi-static friction coefficient mu1 = tan(delta_S)"),
    _par("mu2", "Real", "1", "Dilute-limit friction coefficient mu2 = tan(delta_D) >= mu1"),
    _par("I0", "Real", "1", "Inertial-number scale of the dry law (eqmu3)"),
    _par("J0", "Real", "1", "Viscous-number scale of the suspension law (eqReferee)"),
    _par("M", "Real", "1", "Weissenberg scale of the structural term"),
    _par("Gamma", "Real", "1/s", "Structural relaxation rate (0: no relaxation, yield stress)"),
    _par("grain_diameter", "Real", "m", "Grain diameter d"),
    _par("grain_density", "Real", "kg/m3", "Grain material density rho_p"),
    _par("packing_fraction", "Real", "1", "Packing fraction phi of the flowing layer"),
    _par("fluid_density", "Real", "kg/m3", "Interstitial fluid density rho_f (0: dry grains)"),
    _par("fluid_viscosity", "Real", "Pa.s", "Interstitial fluid viscosity eta_f (sets J)"),
    _par("depth", "Real", "m", "Depth h of the layer"),
    _par("n_elements", "Integer", None, "Finite elements across the depth (graded toward the surface)"),
    _par("order", "Integer", None, "Lagrange degree of the elements, 1 or 2"),
    _par("tolerance", "Real", "1", "Local error of a substep relative to sqrt(g h) + max|u|"),
    _par("max_substep", "Real", "s", "Largest substep of the BDF2 integration"),
    _par("fixed_substep", "Real", "s", "Substeps of exactly this size if > 0 (no error control)"),
    _par("initial", "String", None,
         "Initial state: 'rest' or 'steady' (the steady profile at the start slope)"),
    _out("surface_velocity", "Real", "m/s", "Velocity u(h) of the free surface"),
    _out("mean_velocity", "Real", "m/s", "Depth-averaged velocity"),
    _out("flux", "Real", "m2/s", "Volume flux per unit width, int_0^h u dz"),
    _out("basal_shear_stress", "Real", "Pa", "Shear stress of the law at the base"),
    _out("max_inertial_number", "Real", "1",
         "Largest inertial number I across the layer (the viscous number J for the suspension law)"),
    _out("flow_state", "Integer", None, "Flow state: 0 arrested, 1 creeping, 2 steady, 3 accelerating"),
    Variable("delta_S", "Real", "calculatedParameter", "fixed", "calculated", "deg",
             "Static friction angle atan(mu1)"),
    Variable("delta_D", "Real", "calculatedParameter", "fixed", "calculated", "deg",
             "Dynamic friction angle atan(mu2)"),
)

INPUTS: tuple[str, ...] = tuple(v.name for v in VARIABLES if v.causality == "input")
PARAMETERS: tuple[str, ...] = tuple(v.name for v in VARIABLES if v.causality == "parameter")
OUTPUTS: tuple[str, ...] = tuple(v.name for v in VARIABLES if v.causality == "output")
_SETTABLE = INPUTS + PARAMETERS
_FIXED = frozenset(PARAMETERS)
_SETTABLE_BY_KIND: dict[str, dict[int, str]] = {
    kind: {vr: v.name for vr, v in enumerate(VARIABLES) if v.kind == kind and v.name in _SETTABLE}
    for kind in ("Real", "Integer", "String", "Boolean")
}
_TYPES = {"Real": fmivar.Real, "Integer": fmivar.Integer, "String": fmivar.String}
_KIND = {v.name: v.kind for v in VARIABLES}


@dataclass(frozen=True)
class Engine:
    """The modules the slave uses, loaded from the FMU's private package (or the library)."""

    engine: types.ModuleType  #: fmu_build.layer.engine (``<package>.engine`` in the FMU)
    params: types.ModuleType  #: constitutive.params (``<package>.constitutive.params`` in the FMU)


_ENGINE_LOCK = threading.Lock()
_ENGINE_CACHE: list[Engine] = []  # one per slave module (each build has its own package name)


def engine_modules() -> tuple[str, str]:
    """Names of the engine's and the law parameters' modules this slave uses.

    In the FMU this file is the module ``slave`` of a private package with a name unique to the
    build (see :mod:`fmu_build.layer.build`), beside ``engine`` and the renamed copies of
    ``constitutive`` and ``continuum``; imported from the library it uses the library's.
    """
    # decided by the name, not by files next to this one: an FMU's unpack folder may be gone by
    # the time a later instance reuses the package (FMPy's simulate_fmu removes its own)
    if __package__ and __package__ != LIBRARY_PACKAGE:
        return f"{__package__}.engine", f"{__package__}.constitutive.params"
    return f"{LIBRARY_PACKAGE}.engine", "constitutive.params"


def load_engine() -> Engine:
    """The engine and the law of :func:`engine_modules` (loaded once, under a lock).

    The FMU's copies live under the private package's own top-level name, so importing them
    neither reads nor writes the host's ``constitutive``/``continuum`` entries of ``sys.modules``;
    the import system and the lock make concurrent first instantiations (two threads) safe.
    """
    with _ENGINE_LOCK:
        if not _ENGINE_CACHE:
            engine, params = engine_modules()
            _ENGINE_CACHE.append(Engine(importlib.import_module(engine), importlib.import_module(params)))
        return _ENGINE_CACHE[0]


def _move_to_end_of_sys_path(path: str | None) -> None:
    """Keep one entry of ``path`` in ``sys.path``, last (pythonfmu prepends it per instance)."""
    if not path or path not in sys.path:
        return
    while path in sys.path:
        sys.path.remove(path)
    sys.path.append(path)


class GranularLayer(Fmi2Slave):
    """The inclined granular layer (continuum transient) as an FMI 2.0 co-simulation slave."""

    author = "granular-rheology developers"
    description = (
        "Granular layer on an inclined plane: 1D scikit-fem transient of the mu(I, Wi) / mu(J, Wi) "
        "law of Coquand, Kranz & Sperl, BDF2 substeps; SI units"
    )
    license = "BSD-3-Clause"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        _move_to_end_of_sys_path(self.resources)
        self._modules = load_engine()
        law, settings = self._defaults()
        self._law_defaults = law
        self._mode = "instantiated"
        self.slope = settings.pop("slope", START_SLOPE)
        for name in LAW_PARAMETERS:
            setattr(self, name, getattr(law, name))
        for name in LAYER_PARAMETERS:
            setattr(self, name, settings.get(name, getattr(self._modules.engine.LayerSettings, name)))
        for name in OUTPUTS:
            setattr(self, name, 0 if _KIND[name] == "Integer" else 0.0)
        self._layer: Any = None
        self._layer_key: tuple[Any, ...] | None = None
        self._state: Any = None
        self._state_key: tuple[Any, ...] | None = None
        self._error = ""
        for var in VARIABLES:
            self._register(var)

    # -- setup -------------------------------------------------------------------------------
    def _defaults(self) -> tuple[Any, dict[str, Any]]:
        law = self._modules.params.GLASS_BEADS
        settings: dict[str, Any] = {}
        if self.resources:
            path = os.path.join(self.resources, PARAMETER_FILE)
            if os.path.isfile(path):
                law = self._modules.params.LawParameters.load(path)
            path = os.path.join(self.resources, SETTINGS_FILE)
            if os.path.isfile(path):
                with open(path, encoding="utf-8") as f:
                    settings = dict(json.load(f))
        return law, settings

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
        elif name in ("delta_S", "delta_D"):
            kwargs["getter"] = lambda: self._angle("mu1" if name == "delta_S" else "mu2")
        self.register_variable(_TYPES[var.kind](name, **kwargs))

    # -- the layer -----------------------------------------------------------------------------
    def _build_layer(self) -> str:
        """(Re)build the engine's layer from the parameters; '' or the reason it cannot be built."""
        key = tuple(getattr(self, n) for n in PARAMETERS)
        if key == self._layer_key and self._layer is not None:
            return ""
        eng = self._modules.engine
        try:
            law = self._law_defaults.replace(**{n: getattr(self, n) for n in LAW_PARAMETERS})
            settings = eng.LayerSettings(**{n: getattr(self, n) for n in LAYER_PARAMETERS})
            self._layer = eng.Layer(law, settings)
        except (TypeError, ValueError) as exc:
            self._layer = None
            return f"invalid parameter: {exc}"
        except Exception as exc:  # noqa: BLE001 - nothing may reach the native wrapper
            self._layer = None
            return f"the layer cannot be built: {type(exc).__name__}: {exc}"
        self._layer_key = key
        self._state_key = None
        return ""

    def _initialize(self) -> str:
        """The initial state at the current parameters and slope; '' or why there is none."""
        problem = self._build_layer()
        if problem:
            return problem
        key = (self._layer_key, self.slope)
        if key == self._state_key and self._state is not None:
            return ""
        try:
            self._state = self._layer.initial_state(self.slope)
        except ValueError as exc:
            return f"input {exc}" if str(exc).startswith("slope") else f"invalid initial state: {exc}"
        except Exception as exc:  # noqa: BLE001
            return f"the initial state failed: {type(exc).__name__}: {exc}"
        self._state_key = key
        self._publish(self._layer.outputs(self._state))
        return ""

    def _publish(self, outputs: Any) -> None:
        for name in OUTPUTS:
            setattr(self, name, getattr(outputs, name))

    def _output(self, name: str) -> float | int:
        if self._mode in ("instantiated", "initialization"):
            problem = self._initialize()
            if problem and problem != self._error:
                self._error = problem
                self.log(problem + "; the outputs keep their last values", fmi.Fmi2Status.error)
        return getattr(self, name)

    def _angle(self, name: str) -> float:
        try:
            return math.degrees(math.atan(float(getattr(self, name))))
        except (TypeError, ValueError):
            return 0.0

    # -- FMI life cycle ------------------------------------------------------------------------
    def enter_initialization_mode(self) -> None:
        self._mode = "initialization"

    def exit_initialization_mode(self) -> None:
        self._error = self._initialize()
        if self._error:
            self.log(self._error + "; fmi2DoStep is discarded until the initial state can be made",
                     fmi.Fmi2Status.error)
        self._mode = "step"

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            return self._step(step_size)
        except Exception as exc:  # noqa: BLE001
            self.log(f"fmi2DoStep failed: {type(exc).__name__}: {exc}; the state is unchanged",
                     fmi.Fmi2Status.error)
            return False

    def _step(self, step_size: float) -> bool:
        if self._state is None:  # no initial state yet (a bad start slope or parameter): try again
            self._error = self._initialize()
        if self._error or self._state is None:
            self.log(f"{self._error or 'the layer is not initialized'}; fmi2DoStep discarded",
                     fmi.Fmi2Status.error)
            return False
        eng = self._modules.engine
        try:
            slope = eng.check_slope(self.slope)
        except ValueError as exc:
            self.log(f"input {exc}; fmi2DoStep discarded, the state is unchanged", fmi.Fmi2Status.error)
            return False
        if not (isinstance(step_size, (int, float)) and math.isfinite(step_size) and step_size >= 0.0):
            self.log(f"step size must be finite and >= 0, got {step_size!r} s", fmi.Fmi2Status.error)
            return False
        try:
            state = self._layer.advance(self._state, slope, self._state.time + step_size)
            outputs = self._layer.outputs(state)
        except Exception as exc:  # noqa: BLE001 - ConvergenceError, or anything else
            self.log(
                f"the layer could not be advanced at slope={slope!r} deg from t={self._state.time!r} s "
                f"by {step_size!r} s ({type(exc).__name__}: {exc}); the state is unchanged",
                fmi.Fmi2Status.error,
            )
            return False
        self._state = state
        self._publish(outputs)
        return True

    # -- variable access: log misuse instead of raising ------------------------------------------
    def _set(self, kind: str, vrs: list[int], values: list[Any]) -> None:
        try:
            settable = _SETTABLE_BY_KIND.get(kind, {})
            for vr, value in zip(vrs, values, strict=True):
                name = settable.get(vr)
                if name is not None and self._mode == "step" and name in _FIXED:
                    self.log(f"parameter {name} is fixed: it can be set only before "
                             f"fmi2ExitInitializationMode; the value {value!r} is ignored",
                             fmi.Fmi2Status.error)
                elif name is not None:
                    setattr(self, name, value)
                else:
                    var = VARIABLES[vr] if 0 <= vr < len(VARIABLES) else None
                    what = f"variable {var.name} ({var.causality})" if var and var.kind == kind else \
                        f"no {kind} variable with value reference {vr}:"
                    self.log(f"{what} cannot be set", fmi.Fmi2Status.error)
        except Exception as exc:  # noqa: BLE001
            self.log(f"set{kind} failed: {type(exc).__name__}: {exc}", fmi.Fmi2Status.error)

    def _get(self, kind: str, vrs: list[int], default: Any) -> list[Any]:
        out = []
        for vr in vrs:
            var = VARIABLES[vr] if 0 <= vr < len(VARIABLES) else None
            if var is None or var.kind != kind:
                self.log(f"no {kind} variable with value reference {vr}", fmi.Fmi2Status.error)
                out.append(default)
                continue
            try:
                if self._mode == "step" and var.causality != "calculatedParameter":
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
        return {
            "mode": self._mode, "error": self._error,
            "values": {n: getattr(self, n) for n in INPUTS + PARAMETERS + OUTPUTS},
            "layer": None if self._state is None else self._state.to_dict(),
        }

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        try:
            values = state["values"]
            restored = {n: values[n] for n in INPUTS + PARAMETERS + OUTPUTS}
            layer = state["layer"]
            layer_state = None if layer is None else self._modules.engine.LayerState.from_dict(layer)
            error = str(state["error"])
        except Exception as exc:  # noqa: BLE001
            self.log(f"fmi2SetFMUstate: not a state of this FMU ({exc!r}); the state is unchanged",
                     fmi.Fmi2Status.error)
            return
        for name, value in restored.items():
            setattr(self, name, value)
        # the life-cycle state is the instance's, not the FMU state's: restoring a state taken in
        # initialization mode must not make the fixed parameters settable again (FMI 2.0)
        self._error = error
        problem = self._build_layer()
        if problem:
            self._error = problem
            self.log(f"fmi2SetFMUstate: {problem}", fmi.Fmi2Status.error)
        self._state = layer_state
        self._state_key = (self._layer_key, self.slope) if layer_state is not None else None

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        return json.dumps(state, allow_nan=False).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        try:
            return json.loads(state.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            return {}
