"""Seed 003's fleet presets: every printed value in SI by the exact factor, the copy-error flags,
each derivation rule on a hand-computed example, overrides and errors.

The printed tables are pasted below from the seed's text (tab-separated, thousands commas as
printed) and parsed here, independently of the shipped TOML files; the unit factors are
derived here from their definitions, not read from `jaxhaul._fleet`.
"""

import math
from fractions import Fraction
from importlib import resources

import pytest

from jaxhaul._cli import main
from jaxhaul._fleet import derived as rules
from jaxhaul._fleet import fleet_names, fleet_vehicle

# Seed 003, Tables 1-7, as printed (003_7ba7faf9486cf438.txt, lines 67-126).
SEVEN = ("operating_weight", "gross_power", "inner_turning_radius", "outer_turning_radius",
         "length", "width", "height")  # fmt: skip
FIVE = ("operating_weight", "gross_power", "length", "width", "height")
PRINTED = {
    1: (SEVEN, """\
Load-Haul-Dumps	81,755	234	127	256	357	95	87
Roof Bolters	39,512	148	144	283	355	111	75
Shuttle Cars	59,250	156	-	-	363	142	62
Haul Trucks	248,773	692	211	396	426	143	133
Face Drillers	61,229	166	182	328	554	95	122
Production Drillers	30,021	108	132	224	320	80	107"""),
    2: (SEVEN, """\
CAT CL215	63,940	230	130	252	323	100	75
Sandvik LH208L	56,209	188	117	241	338	109	62
Sandvik LS170L	57,717	230	115	236	349	92	67"""),
    3: (SEVEN, """\
Sandvik LH208L	55,116	150	150	291	471	108	132
Sandvik LS170L	62,832	209	209	327	494	98	154"""),
    4: (FIVE, """\
Sandvik LH208L	60,000	230	371	138	57
Sandvik LS170L	63,500	200	379	156	59"""),
    5: (SEVEN, """\
Atlas Copco MT42	168,650	520	183	350	432	120	106
CAT AD30	132,300	408	198	337	398	104	116
Sandvik TH551	224,900	691	200	370	455	126	124"""),
    6: (SEVEN, """\
Atlas Copco Boomer 282	40,345	78	110	224	466	78	120
Atlas Copco Boomer E1 C	74,957	154	189	339	569	100	125"""),
    7: (SEVEN, """\
Atlas Copco Simba 260	24,912	70	106	201	257	94	111
Sandvik DL331	37,479	99	128	235	386	78	122"""),
}
CATEGORY = {1: None, 2: "lhd", 3: "roof-bolter", 4: "shuttle-car", 5: "haul-truck",
            6: "face-driller", 7: "production-driller"}  # fmt: skip
MEAN_CATEGORY = {
    "Load-Haul-Dumps": "lhd", "Roof Bolters": "roof-bolter", "Shuttle Cars": "shuttle-car",
    "Haul Trucks": "haul-truck", "Face Drillers": "face-driller",
    "Production Drillers": "production-driller",
}  # fmt: skip
ROWS_PER_TABLE = {1: 6, 2: 3, 3: 2, 4: 2, 5: 3, 6: 2, 7: 2}  # as printed

# Exact unit factors from their definitions (international yard and pound, 1959).
LB = Fraction(45359237, 10**8)  # kg
FT = Fraction(3048, 10**4)  # m
INCH = FT / 12  # m
G_N = Fraction(980665, 10**5)  # m/s^2
HP = 550 * FT * LB * G_N  # W: mechanical horsepower, 550 ft lbf/s
FACTOR = {"operating_weight": LB, "gross_power": HP, "inner_turning_radius": INCH,
          "outer_turning_radius": INCH, "length": INCH, "width": INCH, "height": INCH}  # fmt: skip


def _printed_rows():
    for table, (columns, text) in PRINTED.items():
        for line in text.splitlines():
            printed_name, *cells = line.split("\t")
            assert len(cells) == len(columns), line
            values = {c: None if v == "-" else int(v.replace(",", ""))
                      for c, v in zip(columns, cells, strict=True)}  # fmt: skip
            yield table, printed_name, values


def _preset_name(table, printed_name):
    if table == 1:
        return f"{MEAN_CATEGORY[printed_name]}/mean"
    return f"{CATEGORY[table]}/{printed_name.lower().replace(' ', '-')}"


def test_exact_factors():
    # the factors the docs state, to every digit
    assert HP == Fraction("745.69987158227022")
    assert INCH == Fraction("0.0254") and 5280 * FT / 3600 == Fraction("0.44704")
    assert 2000 * LB == Fraction("907.18474")


def test_every_printed_row_is_a_preset_in_si_by_the_exact_factor():
    seen = set()
    for table, printed_name, values in _printed_rows():
        name = _preset_name(table, printed_name)
        v = fleet_vehicle(name)
        seen.add(name)
        assert (v["table"], v["printed_name"]) == (table, printed_name)
        for column, printed in values.items():
            assert v["printed"][column] == ("-" if printed is None else printed), (name, column)
            expected = None if printed is None else float(printed * FACTOR[column])
            # both sides are the float nearest the exact product: equal, no tolerance
            assert v["si"][column] == expected, (name, column)
        assert set(v["si"]) == set(values)  # Table 4 has no radius columns
    assert seen == set(fleet_names())


def test_row_counts_per_table_as_printed():
    counts = {}
    for name in fleet_names():
        t = fleet_vehicle(name)["table"]
        counts[t] = counts.get(t, 0) + 1
    assert counts == ROWS_PER_TABLE
    assert {t: len(text.splitlines()) for t, (_, text) in PRINTED.items()} == ROWS_PER_TABLE


def test_data_files_ship_in_the_package():
    folder = resources.files("jaxhaul.presets").joinpath("underground")
    names = {f.name for f in folder.iterdir()}
    assert {f"table{n}_" in " ".join(names) for n in range(1, 8)} == {True}
    assert "assumptions.toml" in names


def test_copy_errors_and_suspect_values_are_flagged():
    lhd_names = {fleet_vehicle(n)["printed_name"] for n in fleet_names() if n.startswith("lhd/")}
    for name in fleet_names():
        v = fleet_vehicle(name)
        flags = set(v["flags"])
        copied = v["table"] in (3, 4)
        assert ("copied_lhd_name" in flags) == copied, name
        if copied:
            assert v["printed_name"] in lhd_names  # the rows kept, with the LHD names as printed
        assert ("inner_radius_equals_power" in flags) == (v["table"] == 3), name
        assert ("no_turning_radii" in flags) == (v["category"] == "shuttle-car"), name
        assert "turning_radii_inconsistent" not in flags, name
        assert v["weight_basis"] in rules.WEIGHT_BASES
    assert fleet_vehicle("haul-truck/atlas-copco-mt42")["weight_basis"] == "loaded"


def test_rules_on_hand_computed_examples():
    # inner radius 4 m, width 2 m: axle path 5 m; full lock 90 deg: L = 2 * 5 * tan(45 deg) = 10 m
    assert rules.axle_path_radius(4.0, 2.0) == 5.0
    assert rules.wheelbase_articulated(5.0, math.pi / 2) == pytest.approx(10.0, rel=1e-15)
    assert rules.joint_distances(10.0) == (5.0, 5.0)
    # outer corner 1 m outside the 5 m path at radius 10 m: overhang sqrt(100 - 36) = 8 m
    assert rules.outer_overhang(10.0, 5.0, 2.0) == 8.0
    assert math.isnan(rules.outer_overhang(5.5, 5.0, 2.0))
    assert rules.wheelbase_from_length(9.0, 1 / 3) == pytest.approx(3.0, rel=1e-15)
    assert rules.masses(1000.0, "loaded", 0.3) == pytest.approx((1000.0, 700.0), rel=1e-15)
    assert rules.masses(700.0, "empty", 0.3) == pytest.approx((1000.0, 700.0), rel=1e-15)
    assert rules.masses(700.0, "no payload", 0.3) == (700.0, 700.0)
    # (0.4 * 700 + 1.25 * 300) / 1000 = (280 + 375) / 1000
    assert rules.loaded_front_share(0.4, 1.25, 700.0, 300.0) == pytest.approx(0.655, rel=1e-15)
    assert rules.cog_to_front_axle(10.0, 0.655) == pytest.approx(3.45, rel=1e-14)
    # 0.655 * 1000 kg * 9.80665 m/s^2 = 6423.35575 N; the rest 3383.29425 N
    assert rules.axle_loads(1000.0, 0.655) == pytest.approx((6423.35575, 3383.29425), rel=1e-14)
    assert rules.body_masses(1000.0, 0.655) == pytest.approx((655.0, 345.0), rel=1e-14)
    assert rules.cog_height(2.5, 0.4) == pytest.approx(1.0, rel=1e-15)
    assert rules.track_width(2.5, 0.8) == pytest.approx(2.0, rel=1e-15)
    assert rules.box_inertia(12.0, 3.0, 4.0) == 25.0  # 12 (9 + 16) / 12
    # 0.1 per degree = 5.729577951308232 per rad, times 1000 N
    assert rules.cornering_stiffness(1000.0, 0.1) == pytest.approx(5729.577951308232, rel=1e-14)
    assert rules.longitudinal_stiffness(1000.0, 10.0) == 10000.0
    # grade 3/4: sin 0.6, cos 0.8; f_r 0.25: 1000 kg g (0.6 + 0.2) = 7845.32 N; 0.8 * 100 kW over it
    assert rules.ramp_speed(1e5, 0.8, 1000.0, 0.75, 0.25, 100.0) == pytest.approx(
        80000.0 / 7845.32, rel=1e-14)
    assert rules.ramp_speed(1e5, 0.8, 1000.0, 0.75, 0.25, 5.0) == 5.0  # the gear-limited top speed


def test_rules_on_a_preset_by_hand():
    # LHD mean: R_in 127 in, width 95 in: axle path 174.5 in = 4.4323 m;
    # L = 2 * 4.4323 m * tan(42.5 deg / 2) = 8.8646 * 0.388879 = 3.44725 m
    d = fleet_vehicle("lhd/mean")["derived"]
    assert d["R_axle"] == pytest.approx(4.4323, rel=1e-14)
    assert d["L"] == pytest.approx(3.44725, abs=5e-6)  # hand value to 6 digits
    # 81,755 lb = 37,083.444 kg loaded (weight basis 'loaded'), 30 % payload: empty 25,958.41 kg
    assert d["m_loaded"] == pytest.approx(37083.44420935, rel=1e-14)
    assert d["m_empty"] == pytest.approx(25958.410946545, rel=1e-13)
    # front share loaded 0.655 (example above): a = 0.345 L = 1.18930 m
    assert d["a_loaded"] == pytest.approx(0.345 * 3.44725, abs=5e-6)
    assert d["h_cg"] == pytest.approx(0.4 * 87 * 0.0254, rel=1e-14)  # 0.88392 m
    # shuttle cars: no radii, L = 0.33 * length = 0.33 * 363 in = 3.042666 m
    assert fleet_vehicle("shuttle-car/mean")["derived"]["L"] == pytest.approx(3.042666, rel=1e-14)


def test_overrides_replace_derived_values_and_feed_later_rules():
    v = fleet_vehicle("lhd/mean", {"L": 3.0})
    assert v["derived"]["L"] == 3.0 and v["provenance"]["L"] == "override"
    assert v["derived"]["L_f"] == 1.5 and v["provenance"]["L_f"] == "joint_distances"
    assert v["derived"]["a_loaded"] == pytest.approx(0.345 * 3.0, rel=1e-14)
    v = fleet_vehicle("lhd/mean", {"articulation_max_deg": 40.0, "payload_fraction": 0.2})
    assert v["derived"]["L"] == pytest.approx(2 * 4.4323 * math.tan(math.radians(20)), rel=1e-14)
    assert v["derived"]["m_empty"] == pytest.approx(0.8 * 37083.44420935, rel=1e-14)
    assert v["assumptions"]["payload_fraction"] == 0.2
    v = fleet_vehicle("haul-truck/mean", {"C_alpha_f_loaded": 1e6, "max_speed": 5.0})
    assert v["derived"]["C_alpha_f_loaded"] == 1e6 and v["derived"]["max_speed"] == 5.0
    assert v["derived"]["ramp_speed_loaded"] <= 5.0
    rigid = fleet_vehicle("lhd/mean", {"steering": "all-wheel"})
    assert rigid["model"] == "rigid-vehicle" and "L_f" not in rigid["derived"]
    assert rigid["derived"]["L"] == pytest.approx(0.33 * 357 * 0.0254, rel=1e-14)
    assert fleet_vehicle("lhd/mean")["derived"]["L"] == pytest.approx(3.44725, abs=5e-6)  # fresh


def test_clear_errors_name_the_field():
    with pytest.raises(ValueError, match="unknown underground fleet preset 'lhd/nope'"):
        fleet_vehicle("lhd/nope")
    with pytest.raises(ValueError, match="unknown override 'wheelbase'"):
        fleet_vehicle("lhd/mean", {"wheelbase": 3.0})
    with pytest.raises(ValueError, match="unknown override 'L_f'"):  # rigid: no joint
        fleet_vehicle("shuttle-car/mean", {"L_f": 1.0})
    with pytest.raises(ValueError, match="'length' is a printed table value"):
        fleet_vehicle("lhd/mean", {"length": 9.0})
    with pytest.raises(ValueError, match="override 'h_cg' must be a finite number"):
        fleet_vehicle("lhd/mean", {"h_cg": "high"})
    with pytest.raises(ValueError, match="override 'steering' must be one of"):
        fleet_vehicle("lhd/mean", {"steering": "tracked"})
    with pytest.raises(ValueError, match="steering 'articulated' needs the turning radii"):
        fleet_vehicle("shuttle-car/mean", {"steering": "articulated"})
    with pytest.raises(ValueError, match="payload_fraction must be in"):
        fleet_vehicle("lhd/mean", {"payload_fraction": 1.0})
    with pytest.raises(ValueError, match="derived 'L' = -1.0 must be > 0"):
        fleet_vehicle("lhd/mean", {"L": -1.0})


def test_list_shows_the_fleet(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "Underground fleet presets" in out
    for name in fleet_names():
        assert name in out
    line = next(s for s in out.splitlines() if "roof-bolter/sandvik-lh208l" in s)
    assert "copied_lhd_name" in line and "55,116 lb" in line and "25000 kg" in line
