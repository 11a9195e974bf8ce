"""`jaxhaul list [--json]`: the models, road types and presets, with their parameters (the
JSON object: `jaxhaul._config.catalog.model_catalog`)."""


def cmd_list(args) -> int:
    if args.json:
        import json

        from .._config.catalog import model_catalog

        print(json.dumps(model_catalog()))
        return 0
    from .._models import MODELS, parameter_info
    from ..presets import load_preset, preset_names

    print("Models (parameter defaults in SI; see docs/models.md; `jaxhaul list --json`):")
    for name, cls in MODELS.items():
        v = cls()
        print(f"\n  {name}  ({cls.__name__})")
        print(f"    coordinates: {', '.join(v.coordinate_names)}")
        print(f"    tires:       {', '.join(v.tire_names)}")
        print("    parameters:")
        for k, info in parameter_info(cls).items():
            alias = f" [alias {info['alias']}]" if "alias" in info else ""
            print(f"      {k:15s} {info['default']:<11g} {info['unit'] or '':9s} "
                  f"{info['kind'] or '':18s} {info['description'] or ''}{alias}".rstrip())
    from .._config import ROAD_TYPES

    print("\nRoad types ([road] type; grade = rise over run; track = both | left | right | "
          "independent: iso8608 drawn per track; docs/roads.md):")
    for name, text in ROAD_TYPES.items():
        print(f"  {name:10s} {text}")
    print("\nPresets:")
    for name in preset_names():
        preset = load_preset(name)
        print(f"  {name:28s} {preset['model']:20s} {preset.get('description', '')}")
    from .._fleet import fleet_listing
    from .._config.turn import fleet_model_listing

    print("\nUnderground fleet presets (seed 003 Tables 1-7 in SI; operating weight, gross power, "
          "weight basis assumed, flags; derived values: docs/underground_fleet.md):")  # fmt: skip
    print("\n".join(fleet_listing()))
    print("\nUnderground models (jaxhaul turn, with [vehicle] model or a preset; "
          "docs/underground_handling.md):")  # fmt: skip
    for line in fleet_model_listing():
        print(line)
    from .._models import model_names, registered
    from .._rail.rail_models import model_parameters

    print("\nRail models (jaxhaul stability and simulate; docs/rail.md, "
          "docs/general_vehicle.md):")  # fmt: skip
    for model in registered(kind="rail"):
        name, text, cls = model.name, model.description, model.cls
        v = cls()
        params = ", ".join(f"{k}={float(getattr(v, k)):g}" for k in model_parameters(cls))
        names = v.coordinate_names
        shown = ", ".join(names) if len(names) <= 12 else f"{', '.join(names[:8])}, ... " \
            f"({len(names)} in all)"  # fmt: skip
        print(f"\n  {name}  ({cls.__name__}): {text}\n    coordinates: {shown}"
              f"\n    parameters:  {params}")
    print("\nTraction models (jaxhaul traction; docs/rail_traction.md): "
          + ", ".join(model_names(kind="traction")))
    return 0
