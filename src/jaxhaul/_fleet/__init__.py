"""Seed 003's underground fleet: Tables 1-7 as presets in SI, and the derivation rules for what
a dynamic model needs and the tables lack (docs/underground_fleet.md)."""

from .derived import derive as derive
from .tables import UNIT_FACTORS as UNIT_FACTORS
from .tables import fleet_rows as fleet_rows
from .tables import load_tables as load_tables
from .tables import to_si as to_si
from .vehicle import category_assumptions as category_assumptions
from .vehicle import fleet_listing as fleet_listing
from .vehicle import fleet_names as fleet_names
from .vehicle import fleet_vehicle as fleet_vehicle
from .stopping import closed_form_stop as closed_form_stop
from .stopping import friction_brake_force as friction_brake_force
from .stopping import LongitudinalMachine as LongitudinalMachine
from .stopping import msha_limit_m as msha_limit_m
from .stopping import msha_rule_table_ft as msha_rule_table_ft
from .stopping import stop_batch as stop_batch
from .stopping import time_to_close as time_to_close
