"""TOML run configs (interface contract): parse, validate with clear errors, build objects."""

import dataclasses
import sys
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import jax.random as jr
import numpy as np

from .._force.suspension import CONTROL_SWITCHES, DAMPER_LAWS
from .._models import (
    check_command, model_names, parameter_aliases, parameter_defaults, resolve_model,
)  # fmt: skip
from .._road.base import make_road, Road
from .._road.iso8608 import ISO8608_GD_N0, iso8608_profile
from .._road.base import FlatProfile
from .._road.profiles import CosineBump, Harmonic, SumProfile
from .._road.table import read_profile_table
from .._simulate.settings import BATCH_STEPS, DRIVES, METHODS, Scenario, SolverSettings
from .._vehicle.adaptive_car import AdaptiveCar
from .._vehicle.kinds import AnyVehicle
from .._vehicle.quarter_bench import bench_speed, bench_support
from ..presets import load_preset
from .base import (
    ConfigError, check_keys, contract_names, read_toml, table_choice, table_number, table_text,
)  # fmt: skip


MAX_SAVES = 10**6  # saved samples of one run: 1e4 s at 10 ms (a planar truck: ~0.3 GB)


@dataclasses.dataclass
class RunConfig:
    """A parsed config: the (possibly batched) vehicle and everything around it."""

    model: str
    vehicle: AnyVehicle
    design_params: dict[str, np.ndarray]
    road: Road
    scenario: Scenario
    settings: SolverSettings
    raw: dict
    n_designs: int | None  # None: a single run


def single_ride_run(raw: dict, where: str, base_dir: Path, *, required: str, designs: str):
    """(the [where] table, the run config of the other tables) for a command that analyses one
    design of a ride model (`jaxhaul lipschitz`, `bound`, `tune`, `calibrate`): the table must
    be there (`required`: what to put in it), the vehicle must be one design (`designs`: what
    to do instead) and a model the command runs (the registry's)."""

    if where not in raw:
        raise ConfigError(f"[{where}] table is required ({required})")
    run = parse_config({k: v for k, v in raw.items() if k != where}, base_dir)
    if run.n_designs is not None:
        raise ConfigError(f"[vehicle.params] lists several designs; `jaxhaul {where}` {designs}")
    check_model_runs(run.model, where)
    return raw[where], run


def check_model_runs(model: str, command: str) -> None:
    """ConfigError where the registry says `jaxhaul command` does not run `model`."""
    try:
        check_command(model, command)
    except ValueError as e:
        raise ConfigError(f"[vehicle] {e}") from None


def load_config(path: str | Path) -> RunConfig:
    """Read and validate a TOML config file."""
    return parse_config(read_toml(path), base_dir=Path(path).parent)


def parse_config(raw: dict, base_dir: Path = Path(".")) -> RunConfig:
    """Validate a config dict and build vehicle, road, scenario and solver settings."""
    check_keys(raw, ("vehicle", "road", "scenario", "solver", "sweep", "lipschitz", "output"),
                "top level")  # fmt: skip
    if "vehicle" not in raw:
        raise ConfigError("[vehicle] table is required (model = \"quarter-car\" or preset = \"...\")")
    model_path = raw["vehicle"].get("model", "") if isinstance(raw["vehicle"], dict) else ""
    if isinstance(model_path, str) and ":" in model_path:
        folder = str(Path(base_dir).resolve())  # a user's model module may sit beside the config
        if folder not in sys.path:
            sys.path.insert(0, folder)
    model, vehicle, design_params, n = build_vehicle(raw["vehicle"])
    scenario_table = raw.get("scenario", {})
    bench = model in model_names(kind="bench")
    if bench and {"amplitude", "frequency"} & set(scenario_table):
        road, scenario_table = _bench_support(raw, scenario_table)
    else:
        road = build_road(raw.get("road", {"type": "flat"}), base_dir,
                          two_track=is_two_track(vehicle))  # fmt: skip
    scenario = build_scenario(scenario_table, vehicle)
    events = True if bench else None  # the bench: every landing resolved
    settings = build_solver(raw.get("solver", {}), contact_events=events)
    return RunConfig(model, vehicle, design_params, road, scenario, settings, raw, n)


def _bench_support(raw: dict, table: dict):
    """(road, scenario table) of a bench model run at one support motion: [scenario] amplitude
    (m) and frequency (Hz) in place of a road and a speed."""
    where = "scenario"
    if "frequencies" in table:
        raise ConfigError("[scenario] frequencies is for `jaxhaul bench` (a frequency sweep); "
                          "simulate and sweep take one frequency = ... (Hz)")  # fmt: skip
    for clash, fix in (("road", "remove the [road] table"), ("speed", "remove speed")):
        if clash in raw or clash in table:
            raise ConfigError(f"[scenario] amplitude and frequency set the bench support, which "
                              f"is the road and its speed: {fix}")  # fmt: skip
    amplitude = table_number(table, "amplitude", where, nonnegative=True)
    frequency = table_number(table, "frequency", where, positive=True)
    rest = {k: v for k, v in table.items() if k not in ("amplitude", "frequency")}
    return bench_support(amplitude), {**rest, "speed": bench_speed(frequency)}


def vehicle_parameters(table: dict) -> tuple[str, dict]:
    """(model name, parameter name -> value or list of values) after preset and overrides (the
    overrides' descriptive aliases renamed to the contract names, `contract_names`)."""
    check_keys(table, ("model", "preset", "params", "tire_contact", "kinematics", "damper_law",
                       "control_switch"), "vehicle")  # fmt: skip
    params = {}
    if "preset" in table:
        try:
            preset = load_preset(table_text(table, "preset", "vehicle",
                                            "a preset, see `jaxhaul list`"))  # fmt: skip
        except ValueError as e:
            raise ConfigError(f"[vehicle] preset: {e}") from e
        model = preset["model"]
        if "model" in table and table["model"] != model:
            raise ConfigError(
                f"[vehicle] preset {table['preset']!r} is a {model!r}; "
                f"remove model = {table['model']!r} or choose another preset"
            )
        params.update(preset.get("params", {}))
    elif "model" in table:
        model = table_text(table, "model", "vehicle", "a model name or 'package.module:ClassName'")
    else:
        raise ConfigError("[vehicle] needs model = \"...\" or preset = \"...\"")
    try:
        cls = resolve_model(model)
    except ValueError as e:
        raise ConfigError(f"[vehicle] {e}") from e
    overrides = table.get("params", {})
    if not isinstance(overrides, dict):
        raise ConfigError(f"[vehicle.params] must be a table of parameter = value; got {overrides!r}")
    params.update(contract_names(overrides, parameter_aliases(cls), "vehicle.params"))
    return model, params


def build_vehicle(table: dict):
    """(model, vehicle, design_params, n_designs) from a [vehicle] table; lists make a batch."""
    model, params = vehicle_parameters(table)
    cls = resolve_model(model)
    defaults = parameter_defaults(cls)
    if "alpha" in params:
        raise ConfigError("[vehicle.params] alpha: the grade belongs to the road; set [road] grade")
    check_keys(params, defaults, "vehicle.params")
    lengths = {k: len(v) for k, v in params.items() if isinstance(v, list)}
    for key, length in lengths.items():
        if length == 0:
            raise ConfigError(f"[vehicle.params] {key} is an empty list: give a number, or a "
                              f"list of one value per design")  # fmt: skip
    if len(set(lengths.values())) > 1:
        raise ConfigError(f"[vehicle.params] listed designs must have equal lengths; got {lengths}")
    n = next(iter(lengths.values()), None)
    values = {}
    positive = set(cls().positive_parameters())
    for name, default in defaults.items():
        raw = params.get(name, default)
        items = raw if isinstance(raw, list) else [raw]
        for item in items:
            table_number({name: item}, name, "vehicle.params", positive=name in positive,
                    nonnegative=True)  # fmt: skip
        values[name] = np.asarray(raw, dtype=float)
    fields = {f.name for f in dataclasses.fields(cls)}
    structure = {
        "tire_contact": table_choice(table, "tire_contact", "vehicle", ("unilateral", "bilateral"),
                                "unilateral"),
        "kinematics": table_choice(table, "kinematics", "vehicle", ("small-angle", "exact"),
                              "small-angle"),
    }  # fmt: skip
    if "kinematics" not in fields:
        if "kinematics" in table:
            raise ConfigError(f"[vehicle] kinematics: model {model!r} is written small-angle "
                              f"only (as its seed); remove the key")  # fmt: skip
        del structure["kinematics"]
    if "damper_law" in table or "damper_law" in fields:
        if "damper_law" not in fields:
            raise ConfigError(f"[vehicle] damper_law: model {model!r} has linear dampers only "
                              f"(adaptive dampers: quarter-bench, adaptive-car)")  # fmt: skip
        structure["damper_law"] = table_choice(table, "damper_law", "vehicle", DAMPER_LAWS,
                                               "passive")  # fmt: skip
    if "control_switch" in table:
        if "control_switch" not in fields:
            raise ConfigError(f"[vehicle] control_switch: model {model!r} has no on-off damper "
                              f"(quarter-bench: damper_law with control_switch)")  # fmt: skip
        structure["control_switch"] = table_choice(table, "control_switch", "vehicle",
                                                   CONTROL_SWITCHES, "smooth")  # fmt: skip
    if n is None:
        vehicle = cls(**values, **structure)
        return model, vehicle, {}, None
    batched = {k: np.broadcast_to(v, (n,)) for k, v in values.items()}
    vehicle = eqx.filter_vmap(lambda p: cls(**p, **structure))(
        {k: jnp.asarray(v) for k, v in batched.items()}
    )
    return model, vehicle, {k: batched[k] for k in lengths}, n


ROAD_TYPES = {
    "flat": "no irregularity",
    "bump": "cosine bump: height, length, position (its start) [m]",
    "harmonic": "amplitude sin(2 pi x / wavelength + phase): amplitude, wavelength [m], phase",
    "iso8608": "ISO 8608 random profile: class A-H, seed, scale, components",
    "table": "measured profile: file (CSV or XLSX, columns x, h [m])",
    "sum": "[[road.parts]] of the types above, each on its own track",
}


TRACKS = ("both", "left", "right", "independent")  # independent: a random type drawn per track


def build_profile(table: dict, base_dir: Path, where: str = "road", *, right_track=False):
    """A profile from a road table; `right_track`: a random type's draw for the right track of
    `track = "independent"` (the seed's key folded with 1; the left track's is the seed's)."""
    kind = table.get("type", "flat")
    common = ("type", "grade", "track")
    if kind == "flat":
        check_keys(table, common, where)
        return FlatProfile()
    if kind == "bump":
        check_keys(table, common + ("height", "length", "position"), where)
        return CosineBump(
            table_number(table, "height", where),
            table_number(table, "length", where, positive=True),
            table_number(table, "position", where, 0.0),
        )
    if kind == "harmonic":
        check_keys(table, common + ("amplitude", "wavelength", "phase"), where)
        return Harmonic(
            table_number(table, "amplitude", where),
            table_number(table, "wavelength", where, positive=True),
            table_number(table, "phase", where, 0.0),
        )
    if kind == "iso8608":
        check_keys(table, common + ("class", "seed", "scale", "components"), where)
        road_class = table_choice(table, "class", where, tuple(ISO8608_GD_N0), "C")
        seed = table.get("seed", 0)
        if not isinstance(seed, int):
            raise ConfigError(f"[{where}] seed must be an integer; got {seed!r}")
        key = jr.PRNGKey(seed)
        return iso8608_profile(
            road_class,
            key=jr.fold_in(key, 1) if right_track else key,
            scale=table_number(table, "scale", where, 1.0, nonnegative=True),
            n_components=int(table_number(table, "components", where, 256, positive=True)),
        )
    if kind == "table":
        check_keys(table, common + ("file",), where)
        if "file" not in table:
            raise ConfigError(f"[{where}] type = \"table\" needs file = \"profile.csv\" (x, h in m)")
        try:
            return read_profile_table(base_dir / table["file"])
        except ValueError as e:
            raise ConfigError(f"[{where}] file: {e}") from e
    raise ConfigError(
        f"[{where}] type must be one of flat, bump, harmonic, iso8608, table (or sum at the top); "
        f"got {kind!r}"
    )


def _check_random(table: dict, where: str) -> None:
    if table.get("type") != "iso8608":
        raise ConfigError(f"[{where}] track = \"independent\" draws a random profile per track: "
                          f"type = \"iso8608\" only (got {table.get('type', 'flat')!r}; give "
                          f"the same profile with track = \"both\")")  # fmt: skip


def is_two_track(vehicle) -> bool:
    """Whether a vehicle has wheels on both tracks (the spatial truck), so that an ISO 8608
    road's default is a realisation per track."""
    return {1, -1} <= set(getattr(vehicle, "tire_sides", ()))


def build_road(table: dict, base_dir: Path = Path("."), *, two_track: bool = False) -> Road:
    """A Road from a [road] table.

    `track`: "both" (one profile under both tracks), "left" or "right" (the other flat), or
    "independent": an ISO 8608 profile drawn for each track (the left one the seed's, as with
    "both"; the right one independent of it: zero coherence), so a two-track vehicle gets roll
    input. Without `track`, an ISO 8608 profile is "independent" under a `two_track` vehicle
    (two identical tracks would give it no roll input) and "both" otherwise (a single-track
    vehicle sees the mean of the tracks: one realisation keeps the class's roughness); every
    other type is "both". With type = "sum", each [[road.parts]] table may set its own `track`
    (default: the [road] table's, or that rule), so a random surface on both tracks and an
    obstacle under one side's wheels can be combined.
    """
    grade = table_number(table, "grade", "road", 0.0)
    if abs(grade) > 1.0:
        raise ConfigError(
            f"[road] grade is rise over run (0.07 for 7 %); {grade!r} is over 100 %: "
            f"did you mean {grade / 100:g}?"
        )
    def default_track(part):
        return "independent" if two_track and part.get("type") == "iso8608" else "both"

    track = table_choice(table, "track", "road", TRACKS, default_track(table))
    if table.get("type") != "sum":
        if track == "independent":
            _check_random(table, "road")
            return Road(build_profile(table, base_dir),
                        build_profile(table, base_dir, right_track=True), grade)  # fmt: skip
        return make_road(build_profile(table, base_dir), grade=grade, track=track)
    check_keys(table, ("type", "grade", "track", "parts"), "road")
    parts = table.get("parts")
    if not parts or not isinstance(parts, list):
        raise ConfigError("[road] type = \"sum\" needs [[road.parts]] tables")
    sides = {"left": [], "right": []}
    for i, part in enumerate(parts):
        where = f"road.parts[{i}]"
        check_keys(part, tuple(part) if isinstance(part, dict) else (), where)
        if part.get("type") == "sum":
            raise ConfigError(f"[{where}] a part cannot itself be a sum; list its parts instead")
        part_track = table_choice(part, "track", where, TRACKS,
                                  track if "track" in table else default_track(part))
        values = {k: v for k, v in part.items() if k != "track"}
        if part_track == "independent":
            _check_random(part, where)
            sides["left"].append(build_profile(values, base_dir, where))
            sides["right"].append(build_profile(values, base_dir, where, right_track=True))
            continue
        profile = build_profile(values, base_dir, where)
        for side in sides:
            if part_track in ("both", side):
                sides[side].append(profile)
    left, right = (SumProfile(tuple(p)) if p else FlatProfile() for p in sides.values())
    return Road(left, right, grade)


def build_scenario(table: dict, vehicle=None) -> Scenario:
    """A Scenario from a [scenario] table."""
    where = "scenario"
    check_keys(table, ("speed", "x0", "duration", "save_every", "start", "drive", "drive_torque",
                        "throttle"), where)  # fmt: skip
    car = isinstance(vehicle, AdaptiveCar)
    if "throttle" in table and not car:
        raise ConfigError("[scenario] throttle drives the adaptive-car's engine; ride models take "
                          "speed, or drive = \"torque\" with drive_torque")  # fmt: skip
    if car:
        for key in ("drive", "drive_torque", "x0"):
            if key in table:
                raise ConfigError(f"[scenario] {key}: the adaptive-car starts at X = 0 rolling at "
                                  f"speed and is driven by its engine at throttle; remove it")  # fmt: skip
        throttle = table_number(table, "throttle", where, 0.0, nonnegative=True)
        if throttle > 1.0:
            raise ConfigError(f"[scenario] throttle must be in [0, 1]; got {throttle}")
    table_choice(table, "start", where, ("equilibrium",), "equilibrium")
    drive = table_choice(table, "drive", where, DRIVES,
                         "torque" if "drive_torque" in table else "speed")  # fmt: skip
    if drive == "torque" and vehicle is not None and vehicle.longitudinal is None:
        raise ConfigError(
            f"[scenario] drive = \"torque\" needs a vehicle with a longitudinal coordinate X; "
            f"{type(vehicle).__name__} moves at the scenario speed"
        )
    duration = table_number(table, "duration", where, 10.0, positive=True)
    save_every = table_number(table, "save_every", where, 0.01, positive=True)
    if save_every > duration:
        raise ConfigError(f"[scenario] save_every ({save_every} s) must not exceed duration "
                          f"({duration} s)")  # fmt: skip
    if duration / save_every > MAX_SAVES:  # checked before anything is allocated
        raise ConfigError(f"[scenario] duration / save_every = {duration / save_every:.3g} saved "
                          f"samples; a run keeps at most {MAX_SAVES:.0e} (every state, rate and "
                          f"output at each): raise save_every or shorten duration")  # fmt: skip
    return Scenario(
        speed=table_number(table, "speed", where, 10.0 if drive == "speed" else 0.0,
                           nonnegative=True),
        x0=table_number(table, "x0", where, 0.0),
        duration=duration,
        save_every=save_every,
        drive=drive,
        drive_torque=table_number(table, "drive_torque", where, 0.0),
        throttle=table_number(table, "throttle", where, 0.0),
    )


def _flag(table: dict, key: str, where: str, default: bool | None) -> bool | None:
    value = table.get(key, default)
    if not (isinstance(value, bool) or (value is None and default is None)):
        raise ConfigError(f"[{where}] {key} must be true or false; got {value!r}")
    return value


def build_solver(table: dict, *, contact_events: bool | None = None) -> SolverSettings:
    """SolverSettings from a [solver] table (`contact_events`: the default of that key; None:
    on wherever a contact can switch, `SolverSettings`)."""
    where = "solver"
    check_keys(table, ("rtol", "atol", "method", "dtmax", "max_steps", "batch_steps",
                        "contact_events", "checkpoints"), where)  # fmt: skip
    dtmax = table.get("dtmax")
    checkpoints = table.get("checkpoints")
    try:
        return SolverSettings(
            rtol=table_number(table, "rtol", where, 1e-8, positive=True),
            atol=table_number(table, "atol", where, 1e-9, positive=True),
            method=table_choice(table, "method", where, tuple(METHODS), "tsit5"),
            dtmax=None if dtmax is None else table_number(table, "dtmax", where, positive=True),
            max_steps=int(table_number(table, "max_steps", where, 200_000, positive=True)),
            batch_steps=table_choice(table, "batch_steps", where, BATCH_STEPS, "independent"),
            contact_events=_flag(table, "contact_events", where, contact_events),
            checkpoints=None if checkpoints is None else int(
                table_number(table, "checkpoints", where, positive=True)),
        )
    except ConfigError:
        raise
    except ValueError as e:  # a combination SolverSettings refuses
        raise ConfigError(f"[solver] {str(e).removeprefix('solver.')}") from e
