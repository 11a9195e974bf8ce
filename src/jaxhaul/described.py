"""Vehicles assembled from a description (seed 001's generalised model): bodies, joints and
force elements named in a TOML table or a dict, road or rail (docs/general_vehicle.md)."""

from ._general.description import DescriptionError as DescriptionError
from ._general.locomotive import mine_locomotive_description as mine_locomotive_description
from ._general.rail_vehicle import described_rail_vehicle as described_rail_vehicle
from ._general.road_vehicle import described_vehicle as described_vehicle
from ._general.submodels import submodel as submodel, SUBMODELS as SUBMODELS
