"""Vehicle classes made from descriptions: the description's `[parameters]` become the
class's fields (with their values as defaults), its structure a class constant."""

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .description import Description


def _f(x):
    return jnp.asarray(x, dtype=float)


_CLASSES: dict[str, type] = {}  # one class per description and options, for this process


def class_from_description(description: Description, base: type, *, constants: dict,
                           fields: dict | None = None, class_name: str | None = None,
                           module: str | None = None) -> type:
    """A final subclass of `base` with a float field per parameter, the extra `fields`
    (name -> (annotation, eqx.field)), and the class constants (`description` among them).

    The same description with the same options gives the same class, however often it is read:
    a vehicle's class is part of its PyTree structure, so a fresh class per reading would make
    every run of the same model compile anew (the key is the description's and the options'
    `repr`, exact for the frozen dataclasses, numbers and strings they hold)."""
    key = repr((description, base, sorted(constants.items()), class_name, module,
                [(name, annotation, field) for name, (annotation, field) in (fields or {}).items()]))
    if key not in _CLASSES:
        _CLASSES[key] = _new_class(description, base, constants=constants, fields=fields,
                                   class_name=class_name, module=module)  # fmt: skip
    return _CLASSES[key]


def _new_class(description, base, *, constants, fields, class_name, module):
    annotations = {name: Float[Array, ""] for name in description.parameters}
    namespace = {name: eqx.field(converter=_f, default=float(v))
                 for name, v in description.parameters.items()}  # fmt: skip
    for name, (annotation, field) in (fields or {}).items():
        annotations[name], namespace[name] = annotation, field
    for key, value in {"description": description, **constants}.items():
        annotations[key] = ClassVar[type(value)]
        namespace[key] = value
    namespace["__annotations__"] = annotations
    namespace["__doc__"] = (f"{description.name}: a vehicle from a description "
                            f"({len(description.coordinate_names)} coordinates; fields: "
                            f"{', '.join(namespace_fields(annotations))}).")  # fmt: skip
    name = class_name or "".join(p.capitalize() for p in description.name.split())
    if not name.isidentifier():
        name = "DescribedVehicle"
    if module is not None:
        namespace["__module__"] = module
    cls = type(name, (base,), namespace)
    cls.__qualname__ = name
    return cls


def namespace_fields(annotations: dict) -> list[str]:
    return [k for k, v in annotations.items() if getattr(v, "__origin__", None) is not ClassVar]
