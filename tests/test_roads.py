"""Road profiles: shapes, slopes, ISO 8608 class values and variance, tables; jit/vmap/grad."""

import jax
import jax.numpy as jnp
import jax.random as jr
import numpy as np
import pytest

import jaxhaul as jh

# ISO 8608:2016 Table 1 geometric means of Gd(n0), n0 = 0.1 cycles/m, in 1e-6 m^3 (typed from
# the standard, not computed, so a factor-of-100 or class-limit slip would fail here).
ISO_TABLE = {"A": 16, "B": 64, "C": 256, "D": 1024, "E": 4096, "F": 16384, "G": 65536,
             "H": 262144}  # fmt: skip


def test_iso8608_class_values():
    for road_class, gd in ISO_TABLE.items():
        np.testing.assert_allclose(jh.ISO8608_GD_N0[road_class], gd * 1e-6, rtol=1e-15)
        np.testing.assert_allclose(jh.iso8608_psd(jnp.array(0.2), road_class), gd * 1e-6 / 4,
                                   rtol=1e-14)  # fmt: skip


def test_iso8608_profile_variance_matches_psd_integral():
    profile = jh.iso8608_profile("C", key=jr.PRNGKey(0), n_components=512)
    discrete = float(jnp.sum(profile.amplitudes**2) / 2)
    # 2e-3: midpoint rule on 512 log-spaced bins of n^-2
    np.testing.assert_allclose(discrete, jh.iso8608_variance("C"), rtol=2e-3)
    x = jnp.linspace(0.0, 20_000.0, 400_001)
    sample = float(jnp.var(jax.vmap(profile.height)(x)))
    # 5 %: a finite 20 km record of the lowest waves (90 m long) leaves ~2 % sampling scatter
    np.testing.assert_allclose(sample, discrete, rtol=0.05)


def test_iso8608_seed_reproducible_and_class_scales_heights():
    a = jh.iso8608_profile("B", key=jr.PRNGKey(3))
    b = jh.iso8608_profile("B", key=jr.PRNGKey(3))
    d = jh.iso8608_profile("D", key=jr.PRNGKey(3))
    np.testing.assert_array_equal(a.phases, b.phases)
    np.testing.assert_allclose(d.height(12.3), 4.0 * a.height(12.3), rtol=1e-12)  # sqrt(16)
    with pytest.raises(ValueError, match="class must be one of A-H"):
        jh.iso8608_profile("Z", key=jr.PRNGKey(0))


def test_cosine_bump_shape_and_slope():
    bump = jh.CosineBump(0.2, 2.0, 30.0)
    np.testing.assert_allclose(bump.height(31.0), 0.2, rtol=1e-15)
    assert float(bump.height(29.9)) == 0.0 and float(bump.height(32.1)) == 0.0
    x = 30.5
    np.testing.assert_allclose(jh.slope(bump, x), 0.1 * np.pi * np.sin(np.pi * 0.5), rtol=1e-13)


def test_harmonic_slope_and_grade_angle():
    h = jh.Harmonic(0.02, 7.0)
    x = 1.234
    np.testing.assert_allclose(jh.slope(h, x), 0.02 * 2 * np.pi / 7 * np.cos(2 * np.pi * x / 7),
                               rtol=1e-13)  # fmt: skip
    road = jh.make_road(h, grade=0.07)
    np.testing.assert_allclose(road.angle, np.arctan(0.07), rtol=1e-15)


def test_tracks_left_right_and_centre():
    road = jh.make_road(jh.Harmonic(0.02, 7.0), track="left")
    x = 2.0
    left = float(jh.Harmonic(0.02, 7.0).height(x))
    assert float(road.height(x, 1)) == left and float(road.height(x, -1)) == 0.0
    np.testing.assert_allclose(road.height(x, 0), left / 2, rtol=1e-15)
    with pytest.raises(ValueError, match="track must be"):
        jh.make_road(jh.FlatProfile(), track="middle")


def test_table_profile_from_csv(tmp_path):
    path = tmp_path / "road.csv"
    path.write_text("x_m,h_m\n0,0\n1,0.01\n2,0.03\n")
    profile = jh.read_profile_table(path)
    np.testing.assert_allclose(profile.height(1.5), 0.02, rtol=1e-14)
    np.testing.assert_allclose(jh.slope(profile, 1.5), 0.02, rtol=1e-12)
    (tmp_path / "bad.csv").write_text("0,0\n2,1\n1,0\n")
    with pytest.raises(ValueError, match="strictly increasing"):
        jh.read_profile_table(tmp_path / "bad.csv")
    with pytest.raises(ValueError, match="not found"):
        jh.read_profile_table(tmp_path / "missing.csv")


def test_roads_are_jit_vmap_and_grad_safe():
    profile = jh.SumProfile((jh.CosineBump(0.2, 2.0, 3.0), jh.Harmonic(0.01, 2.3),
                             jh.iso8608_profile("A", key=jr.PRNGKey(1))))  # fmt: skip
    road = jh.make_road(profile)
    xs = jnp.linspace(0.0, 6.0, 13)
    heights = jax.jit(jax.vmap(lambda x: road.height(x, 1)))(xs)
    np.testing.assert_allclose(heights, [road.height(x, 1) for x in xs], rtol=1e-12)
    d_height = jax.grad(lambda hb: jh.CosineBump(hb, 2.0, 3.0).height(4.0))(0.2)
    np.testing.assert_allclose(d_height, 1.0, rtol=1e-15)


def test_table_profile_from_xlsx(tmp_path):
    import openpyxl

    book = openpyxl.Workbook()
    sheet = book.active
    sheet.append(["x [m]", "h [m]"])
    for row in ([0.0, 0.0], [2.0, 0.04], [4.0, 0.0]):
        sheet.append(row)
    book.save(tmp_path / "road.xlsx")
    profile = jh.read_profile_table(tmp_path / "road.xlsx")
    np.testing.assert_allclose(profile.height(3.0), 0.02, rtol=1e-14)


def test_independent_tracks_draw_one_iso_profile_per_track():
    from jaxhaul._config import ConfigError, build_road

    x = jnp.linspace(0.0, 200.0, 41)
    heights = jax.vmap(lambda p, x: p.height(x), in_axes=(None, 0))
    road = build_road({"type": "iso8608", "class": "D", "seed": 4, "track": "independent"})
    both = build_road({"type": "iso8608", "class": "D", "seed": 4})
    # the left track is the seed's draw, as with track = "both"; the right one is the draw of
    # the seed's key folded with 1, built here by hand: the same arithmetic, so exactly equal
    np.testing.assert_array_equal(heights(road.left, x), heights(both.left, x))
    other = jh.iso8608_profile("D", key=jr.fold_in(jr.PRNGKey(4), 1))
    np.testing.assert_array_equal(heights(road.right, x), heights(other, x))
    assert not np.allclose(heights(road.left, x), heights(road.right, x))  # roll input
    # in a sum, beside an obstacle under one track
    summed = build_road({"type": "sum", "parts": [
        {"type": "iso8608", "class": "D", "seed": 4, "track": "independent"},
        {"type": "bump", "height": 0.2, "length": 0.5, "position": 30.0, "track": "left"}]})
    np.testing.assert_array_equal(heights(summed.right, x), heights(other, x))
    assert len(summed.left.parts) == 2
    with pytest.raises(ConfigError, match=r"track = \"independent\" draws a random profile"):
        build_road({"type": "bump", "height": 0.1, "length": 1.0, "track": "independent"})


def test_an_iso_road_under_a_two_track_vehicle_is_one_draw_per_track_by_default():
    # a spatial truck on an ISO 8608 road without `track` gets independent left and right
    # realisations (identical tracks would give it no roll input); a single-track vehicle
    # keeps one realisation (it sees the mean of the tracks: two draws would halve its
    # roughness's variance); `track = "both"` asks for the same profile under both
    road = {"type": "iso8608", "class": "D", "seed": 4}
    x = jnp.linspace(0.0, 200.0, 41)
    heights = jax.vmap(lambda p, x: p.height(x), in_axes=(None, 0))
    truck = jh.parse_config({"vehicle": {"model": "spatial-dump-truck"}, "road": road}).road
    independent = jh.parse_config({"vehicle": {"model": "spatial-dump-truck"},
                                   "road": road | {"track": "independent"}}).road  # fmt: skip
    for side in ("left", "right"):
        np.testing.assert_array_equal(heights(getattr(truck, side), x),
                                      heights(getattr(independent, side), x))  # fmt: skip
    for model in ("quarter-car", "planar-dump-truck"):
        single = jh.parse_config({"vehicle": {"model": model}, "road": road}).road
        np.testing.assert_array_equal(heights(single.left, x), heights(single.right, x))
    same = jh.parse_config({"vehicle": {"model": "spatial-dump-truck"},
                            "road": road | {"track": "both"}}).road  # fmt: skip
    np.testing.assert_array_equal(heights(same.left, x), heights(same.right, x))
    # in a sum, an ISO part without a track follows the rule, an obstacle stays on both tracks
    summed = jh.parse_config({"vehicle": {"model": "spatial-dump-truck"}, "road": {
        "type": "sum", "parts": [road, {"type": "bump", "height": 0.2, "length": 0.5,
                                        "position": 30.0}]}}).road  # fmt: skip
    np.testing.assert_array_equal(heights(summed.right.parts[0], x),
                                  heights(independent.right, x))  # fmt: skip
    bump = heights(summed.left.parts[1], x)
    np.testing.assert_array_equal(bump, heights(summed.right.parts[1], x))
