"""The sweep specification (TOML), its checks, and its expansion into tasks: one `fmu-tools run` each.

docs/sweeps.md describes the format. Everything that can be checked without running anything is checked here, so
that a typo fails before a cluster spends an hour on it: unknown keys, missing or unreadable scenario files, a
parameter for an FMU the scenario does not have, a parameter set twice.
"""

import tomllib
from dataclasses import dataclass
from pathlib import Path

# Figures of metrics.json's "metrics" the table shows when the spec names none: the suite's drive-quality
# figures. All are deterministic (unlike wall_time_s and real_time_factor), so two runs give the same table.
DEFAULT_METRICS = (
    "rmsse_kmh",
    "max_abs_error_kmh",
    "band.events",
    "j2951.iwr_pct",
    "j2951.ascr_pct",
    "pedals.pedal_reversals_per_km",
    "pedals.accelerator_pumping.max_reversals",
    "pedals.brake_pumping.max_reversals",
    "pedals.steady_cruise.brake_applications_per_km",
)

# The name a vehicle's bare parameters go to: the vehicle FMU's instance in every scenario of tools/scenarios.
VEHICLE_INSTANCE = "vehicle"

# The one vehicle and the one parameter set of a spec that names none: the scenario as it is.
AS_SCENARIO = "as_scenario"

SPEC_KEYS = {"description", "scenarios", "controllers", "metrics", "vehicles", "parameter_sets"}
VEHICLE_KEYS = {"description", "scenarios", "parameters"}


class SpecError(ValueError):
    """A sweep specification that cannot run; the message names the file, the entry and what is wrong."""


@dataclass(frozen=True)
class Vehicle:
    """A named vehicle: parameters on top of each scenario's, and optionally scenarios of its own (a vehicle that
    is another FMU comes with the scenarios that connect it)."""

    name: str
    settings: dict[str, object]
    scenarios: tuple[Path, ...] | None


@dataclass(frozen=True)
class Spec:
    """A checked sweep specification: every path absolute, every parameter as `FMU.NAME`."""

    path: Path
    scenarios: tuple[Path, ...]
    controllers: tuple[str, ...]
    metrics: tuple[str, ...]
    vehicles: tuple[Vehicle, ...]
    parameter_sets: dict[str, dict[str, object]]


@dataclass(frozen=True)
class Task:
    """One run of the cross product; `settings` are the `--set` arguments, the vehicle's first."""

    vehicle: str
    scenario: str
    scenario_path: Path
    parameter_set: str
    controller: str
    settings: tuple[str, ...]


def load_spec(path: Path) -> Spec:
    """Reads and checks a spec file; scenario paths are relative to the spec's own folder."""
    path = Path(path).resolve()
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise SpecError(f"{path}: cannot read it: {error.strerror}") from None
    except tomllib.TOMLDecodeError as error:
        raise SpecError(f"{path}: not valid TOML: {error}") from None
    return parse_spec(document, path)


def parse_spec(document: dict, path: Path) -> Spec:
    """Checks a spec already read as TOML; `path` names it in errors and anchors its relative paths."""
    where = str(path)
    _refuse_unknown_keys(document, SPEC_KEYS, where)
    base = path.parent

    scenarios = tuple(_scenario_paths(document.get("scenarios", []), base, f"{where}: scenarios"))
    controllers = tuple(_names(document.get("controllers"), f"{where}: controllers", required=True))
    metrics = tuple(_names(document.get("metrics", list(DEFAULT_METRICS)), f"{where}: metrics", required=True))

    vehicles_table = _table(document.get("vehicles", {}), f"{where}: vehicles")
    vehicles = tuple(_vehicle(name, entry, base, f"{where}: vehicles.{name}")
                     for name, entry in vehicles_table.items()) or (Vehicle(AS_SCENARIO, {}, None),)
    for vehicle in vehicles:
        if vehicle.scenarios is None and not scenarios:
            raise SpecError(f"{where}: no scenarios: give `scenarios = [...]`, or scenarios for vehicle "
                            f"{vehicle.name!r}")

    sets_table = _table(document.get("parameter_sets", {}), f"{where}: parameter_sets")
    parameter_sets = {name: _fmu_settings(entry, f"{where}: parameter_sets.{name}", bare_instance=None)
                      for name, entry in sets_table.items()} or {AS_SCENARIO: {}}

    spec = Spec(path, scenarios, controllers, metrics, vehicles, parameter_sets)
    expand(spec)  # the checks that need the scenarios: their FMUs, their names, parameters set twice
    return spec


def expand(spec: Spec) -> list[Task]:
    """The cross product, in the spec's order: vehicles, each one's scenarios, parameter sets, controllers."""
    tasks = []
    for vehicle in spec.vehicles:
        scenario_paths = vehicle.scenarios if vehicle.scenarios is not None else spec.scenarios
        labels: dict[str, Path] = {}
        for scenario_path in scenario_paths:
            label = scenario_path.stem
            if label in labels and labels[label] != scenario_path:
                raise SpecError(f"{spec.path}: vehicle {vehicle.name!r} has two scenarios named {label!r}: "
                                f"{labels[label]} and {scenario_path} (the table names scenarios by file stem)")
            labels[label] = scenario_path
            instances = scenario_fmu_names(scenario_path)
            for set_name, parameters in spec.parameter_sets.items():
                twice = sorted(set(vehicle.settings) & set(parameters))
                if twice:
                    raise SpecError(f"{spec.path}: vehicle {vehicle.name!r} and parameter set {set_name!r} both set "
                                    f"{', '.join(twice)}: say it in one of them")
                settings = vehicle.settings | parameters
                for name in settings:
                    if name.split(".", 1)[0] not in instances:
                        owner = (f"vehicle {vehicle.name!r}" if name in vehicle.settings
                                 else f"parameter set {set_name!r}")
                        raise SpecError(f"{spec.path}: {owner} sets {name}, but scenario {scenario_path} has no "
                                        f"FMU {name.split('.', 1)[0]!r} (its FMUs: {', '.join(instances)})")
                arguments = tuple(f"{name}={_set_value(value)}" for name, value in settings.items())
                for controller in spec.controllers:
                    tasks.append(Task(vehicle.name, label, scenario_path, set_name, controller, arguments))
    return tasks


def scenario_fmu_names(path: Path) -> list[str]:
    """The FMU instance names of a scenario file (its `[[fmu]]` names), which `--set` addresses."""
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise SpecError(f"scenario {path}: cannot read it: {error.strerror}") from None
    except tomllib.TOMLDecodeError as error:
        raise SpecError(f"scenario {path}: not valid TOML: {error}") from None
    return [str(fmu.get("name")) for fmu in document.get("fmu", []) if isinstance(fmu, dict)]


def _vehicle(name: str, entry: object, base: Path, where: str) -> Vehicle:
    entry = _table(entry, where)
    _refuse_unknown_keys(entry, VEHICLE_KEYS, where)
    scenarios = (tuple(_scenario_paths(entry["scenarios"], base, f"{where}.scenarios"))
                 if "scenarios" in entry else None)
    if scenarios == ():
        raise SpecError(f"{where}.scenarios: empty: leave the key out to run the sweep's scenarios")
    settings = _fmu_settings(entry.get("parameters", {}), f"{where}.parameters", bare_instance=VEHICLE_INSTANCE)
    return Vehicle(name, settings, scenarios)


def _fmu_settings(entry: object, where: str, bare_instance: str | None) -> dict[str, object]:
    """`FMU.NAME` -> value from a table written with dotted keys (`driver.gas_kp = 300`, which TOML reads as a
    table per FMU) or quoted ones (`"driver.gas_kp" = 300`); a bare name goes to `bare_instance`, if any."""
    settings: dict[str, object] = {}

    def add(name: str, value: object) -> None:
        if name in settings:
            raise SpecError(f"{where}: {name} is set twice")
        settings[name] = value

    for key, value in _table(entry, where).items():
        if isinstance(value, dict):
            for parameter, inner in value.items():
                if isinstance(inner, dict):
                    raise SpecError(f"{where}: {key}.{parameter}: a table; a parameter is FMU.NAME = value")
                add(f"{key}.{parameter}", inner)
        elif "." in key:
            add(key, value)
        elif bare_instance is not None:
            add(f"{bare_instance}.{key}", value)
        else:
            raise SpecError(f"{where}: {key!r} names no FMU: write it as FMU.NAME, e.g. driver.{key}")
    for name, value in settings.items():
        _set_value(value, f"{where}: {name}")
    return settings


def _set_value(value: object, where: str = "") -> str:
    """A TOML value as `fmu-tools run --set` reads it for the variable's type (it parses the text)."""
    if isinstance(value, bool):  # before int: a bool is an int in Python
        return "true" if value else "false"
    if isinstance(value, int | str):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # the shortest text that reads back as the same double
    raise SpecError(f"{where}: {value!r} is a {type(value).__name__}; a parameter is a number, a boolean or a "
                    "string")


def _scenario_paths(value: object, base: Path, where: str) -> list[Path]:
    paths = []
    for text in _names(value, where, required=False):
        path = (base / text).resolve()
        if not path.is_file():
            raise SpecError(f"{where}: {text}: no such scenario file ({path})")
        paths.append(path)
    return paths


def _names(value: object, where: str, required: bool) -> list[str]:
    """A list of distinct strings."""
    if value is None or (required and value == []):
        raise SpecError(f"{where}: missing: give a list, e.g. {where.rsplit(' ', 1)[-1]} = [\"...\"]")
    if not isinstance(value, list) or not all(isinstance(item, str) for item in value):
        raise SpecError(f"{where}: expected a list of strings, got {value!r}")
    repeated = sorted({item for item in value if value.count(item) > 1})
    if repeated:
        raise SpecError(f"{where}: {', '.join(repeated)} listed twice")
    return list(value)


def _table(value: object, where: str) -> dict:
    if not isinstance(value, dict):
        raise SpecError(f"{where}: expected a table, got {value!r}")
    return value


def _refuse_unknown_keys(table: dict, known: set[str], where: str) -> None:
    unknown = sorted(set(table) - known)
    if unknown:
        raise SpecError(f"{where}: unknown key {', '.join(unknown)} (known: {', '.join(sorted(known))})")
