"""The platform model: default layout, validation, immutability, equality and TOML files."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

import etzd
from etzd import StewartPlatform


@pytest.fixture(scope="module")
def default() -> StewartPlatform:
    return StewartPlatform.default()


def polar_deg(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.hypot(points[:, 0], points[:, 1]), np.degrees(np.arctan2(points[:, 1], points[:, 0]))


def wrap_deg(angle):
    return (np.asarray(angle) + 180.0) % 360.0 - 180.0


def asymmetric_platform(**options) -> StewartPlatform:
    """Explicit, irregular joints (seeded) with per-leg strokes and non-default settings."""
    rng = np.random.default_rng(7)
    ref = StewartPlatform.default()
    a = ref.base_joints + rng.uniform(-0.02, 0.02, (6, 3))
    b = ref.platform_joints + rng.uniform(-0.02, 0.02, (6, 3))
    home = np.linalg.norm(b + [0.0, 0.0, 0.47] - a, axis=1)
    settings = dict(
        max_leg_speed=0.35, max_condition=500.0, fk_tolerance=1e-11, fk_max_iterations=30, name='Bob\'s "bench" hexapod'
    )
    settings.update(options)
    return StewartPlatform(a, b, 0.47, home - rng.uniform(0.1, 0.2, 6), home + rng.uniform(0.1, 0.2, 6), **settings)


def assert_raises(exc_type, pattern, func, *args, **kwargs) -> str:
    with pytest.raises(exc_type) as info:
        func(*args, **kwargs)
    assert isinstance(info.value, etzd.EtzdError) and isinstance(info.value, ValueError)
    assert re.search(pattern, str(info.value)), str(info.value)
    return str(info.value)


# --------------------------------------------------------------------------- the default layout


def test_default_joint_layout(default):
    base_r, base_deg = polar_deg(default.base_joints)
    plat_r, plat_deg = polar_deg(default.platform_joints)
    np.testing.assert_allclose(base_r, 0.5, rtol=1e-15)
    np.testing.assert_allclose(plat_r, 0.3, rtol=1e-15)
    np.testing.assert_array_equal(default.base_joints[:, 2], 0.0)
    np.testing.assert_array_equal(default.platform_joints[:, 2], 0.0)
    np.testing.assert_allclose(wrap_deg(base_deg - [-15, 15, 105, 135, 225, 255]), 0.0, atol=1e-12)
    # Platform pairs at 120k + 60 +- 15; leg i goes from base angle 120k + 15s to platform angle 120k + 45s.
    np.testing.assert_allclose(wrap_deg(plat_deg - [-45, 45, 75, 165, 195, 285]), 0.0, atol=1e-12)
    np.testing.assert_allclose(wrap_deg(plat_deg - base_deg), [-30, 30] * 3, atol=1e-12)
    assert default.home_height == 0.5
    assert default.max_leg_speed == 0.5
    assert default.name == "default"


def test_default_legs_do_not_cross_even_in_the_top_view(default):
    """No two legs' top-view projections intersect (zig-zag: a base pair's legs diverge)."""
    a, b = default.base_joints[:, :2], default.platform_joints[:, :2]
    for i in range(6):
        for j in range(i + 1, 6):
            # Solve a_i + s (b_i - a_i) = a_j + t (b_j - a_j) for s, t.
            s, t = np.linalg.solve(np.column_stack([b[i] - a[i], a[j] - b[j]]), a[j] - a[i])
            assert not (0 <= s <= 1 and 0 <= t <= 1), (i, j, s, t)


def test_default_home_leg_lengths_and_stroke(default):
    # 0.5^2 + 0.3^2 - 2 * 0.5 * 0.3 * cos(30 deg) horizontally, plus 0.5^2 vertically.
    home = default.home_leg_lengths
    np.testing.assert_allclose(home, np.sqrt(0.59 - 0.3 * np.cos(np.radians(30))), rtol=1e-15)
    assert round(home[0], 6) == 0.574624
    stroke_up, stroke_down = default.max_leg_length - home, home - default.min_leg_length
    np.testing.assert_allclose(stroke_up, stroke_down, atol=1e-15)
    np.testing.assert_allclose(stroke_up, stroke_up[0], atol=1e-15)
    assert 0.15 - 1e-12 <= stroke_up[0] <= 0.2  # docs/design.md: +-0.15 m (the code may add a margin)


def test_symmetric_defaults_follow_the_parameters():
    p = StewartPlatform.symmetric(base_radius=0.6, platform_radius=0.25, home_height=0.55, stroke=0.1)
    base_r, _ = polar_deg(p.base_joints)
    plat_r, _ = polar_deg(p.platform_joints)
    np.testing.assert_allclose(base_r, 0.6)
    np.testing.assert_allclose(plat_r, 0.25)
    np.testing.assert_allclose(p.max_leg_length - p.min_leg_length, 0.2, atol=1e-15)
    expected = np.sqrt(0.6**2 + 0.25**2 - 2 * 0.6 * 0.25 * np.cos(np.radians(30)) + 0.55**2)
    np.testing.assert_allclose(p.home_leg_lengths, expected, rtol=1e-15)
    assert p.name == "symmetric"


def test_describe_summarises(default):
    text = default.describe()
    assert "'default'" in text and "6.66667" in text and "0.574624" in text
    assert len(text.splitlines()) == 5 + 6


# --------------------------------------------------------------------------- immutability, equality


def test_platform_is_immutable(default):
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.home_height = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.name = "other"  # type: ignore[misc]
    for attr in ("base_joints", "platform_joints", "min_leg_length", "max_leg_length", "model"):
        arr = getattr(default, attr)
        assert not arr.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0


def test_platform_copies_its_inputs():
    ref = StewartPlatform.default()
    a, b = ref.base_joints.copy(), ref.platform_joints.copy()
    lo, hi = ref.min_leg_length.copy(), ref.max_leg_length.copy()
    p = StewartPlatform(a, b, 0.5, lo, hi)
    a[0, 0] = b[0, 0] = lo[0] = hi[0] = 99.0
    np.testing.assert_array_equal(p.base_joints, ref.base_joints)
    np.testing.assert_array_equal(p.platform_joints, ref.platform_joints)
    np.testing.assert_array_equal(p.min_leg_length, ref.min_leg_length)
    np.testing.assert_array_equal(p.max_leg_length, ref.max_leg_length)


def test_scalar_stroke_limits_broadcast_to_every_leg():
    ref = StewartPlatform.default()
    p = StewartPlatform(ref.base_joints, ref.platform_joints, 0.5, 0.5, 0.8)
    np.testing.assert_array_equal(p.min_leg_length, np.full(6, 0.5))
    np.testing.assert_array_equal(p.max_leg_length, np.full(6, 0.8))


def test_equality(default):
    assert default == StewartPlatform.default()
    assert default != StewartPlatform.symmetric(name="default", base_radius=0.51)
    assert default != StewartPlatform.symmetric(name="other")
    assert default != dataclasses.replace(default, max_condition=999.0)
    assert default != "default"
    with pytest.raises(TypeError):
        hash(default)


# --------------------------------------------------------------------------- validation


def _joints(**override):
    ref = StewartPlatform.default()
    fields = dict(
        base_joints=ref.base_joints,
        platform_joints=ref.platform_joints,
        home_height=0.5,
        min_leg_length=ref.min_leg_length,
        max_leg_length=ref.max_leg_length,
    )
    fields.update(override)
    return fields


@pytest.mark.parametrize(
    ("override", "pattern"),
    [
        (dict(base_joints=np.zeros((5, 3))), r"^base_joints: expected shape \(6, 3\), got \(5, 3\)"),
        (dict(platform_joints=np.zeros((6, 2))), r"^platform_joints: expected shape \(6, 3\), got \(6, 2\)"),
        (dict(base_joints=[["a", "b", "c"]] * 6), r"^base_joints: expected numbers of shape \(6, 3\)"),
        (dict(platform_joints=[[0, 0, 0]] * 5 + [[0, 0]]), r"^platform_joints: expected numbers of shape"),
        (dict(base_joints=np.full((6, 3), np.nan)), r"^base_joints: non-finite value nan at index \(0, 0\)"),
        (
            dict(platform_joints=np.where(np.eye(6, 3) > 0, np.inf, 0.1)),
            r"^platform_joints: non-finite value inf at",
        ),
        (dict(home_height=0.0), r"^home_height: expected a positive finite number, got 0\.0"),
        (dict(home_height=-0.5), r"^home_height: expected a positive finite number"),
        (dict(home_height=float("nan")), r"^home_height: expected a positive finite number, got nan"),
        (dict(home_height="0.5"), r"^home_height: expected a positive finite number, got '0\.5'"),
        (dict(max_leg_speed=0.0), r"^max_leg_speed: expected a positive finite number"),
        (dict(max_condition=float("inf")), r"^max_condition: expected a positive finite number, got inf"),
        (dict(fk_tolerance=-1e-12), r"^fk_tolerance: expected a positive finite number"),
        (dict(fk_max_iterations=0), r"^fk_max_iterations: expected a positive integer, got 0"),
        (dict(fk_max_iterations=2.5), r"^fk_max_iterations: expected a positive integer, got 2\.5"),
        (dict(min_leg_length=np.full(5, 0.5)), r"^min_leg_length: expected a number or 6 numbers"),
        (dict(max_leg_length="long"), r"^max_leg_length: expected a number or 6 numbers"),
        (
            dict(max_leg_length=[0.8, 0.8, np.nan, 0.8, 0.8, 0.8]),
            r"^max_leg_length: non-finite value nan at",
        ),
        (dict(min_leg_length=0.9, max_leg_length=0.8), r"^leg 1: stroke \[0\.9, 0\.8\] m is not 0 < min < max"),
        (dict(min_leg_length=[0.5] * 5 + [-0.1]), r"^leg 6: stroke \[-0\.1, .*\] m is not 0 < min < max"),
    ],
)
def test_bad_constructor_arguments(override, pattern):
    assert_raises(etzd.GeometryError, pattern, StewartPlatform, **_joints(**override))


def test_coincident_joints():
    a = StewartPlatform.default().base_joints.copy()
    a[4] = a[1]
    assert_raises(
        etzd.GeometryError, r"^base_joints: joints 2 and 5 coincide at \[", StewartPlatform, **_joints(base_joints=a)
    )
    b = StewartPlatform.default().platform_joints.copy()
    b[5] = b[0] + 1e-13
    assert_raises(
        etzd.GeometryError, r"^platform_joints: joints 1 and 6 coincide", StewartPlatform, **_joints(platform_joints=b)
    )


def test_collinear_joints():
    line = np.outer(np.linspace(-0.3, 0.3, 6), [1.0, 1.0, 0.0])
    assert_raises(
        etzd.GeometryError,
        r"^platform_joints: all six joints are collinear",
        StewartPlatform,
        **_joints(platform_joints=line, min_leg_length=0.1, max_leg_length=2.0),
    )
    assert_raises(
        etzd.GeometryError,
        r"^base_joints: all six joints are collinear",
        StewartPlatform,
        **_joints(base_joints=line * 2, min_leg_length=0.1, max_leg_length=2.0),
    )


def test_home_pose_outside_the_stroke():
    home = StewartPlatform.default().home_leg_lengths
    lo = home - 0.1
    lo[3] = home[3] + 0.01
    msg = assert_raises(
        etzd.GeometryError,
        r"^home pose outside the stroke: leg 4 length 0\.574624 m not in \[",
        StewartPlatform,
        **_joints(min_leg_length=lo, max_leg_length=home + 0.1),
    )
    assert f"[{lo[3]:.6f}, {home[3] + 0.1:.6f}] m" in msg


def test_jacobian_singular_at_home():
    # Platform joints directly above the base joints: six vertical, parallel legs (no x, y stiffness).
    ref = StewartPlatform.default()
    assert_raises(
        etzd.GeometryError,
        r"^the Jacobian at the home pose is singular or near-singular \(condition number "
        r"inf > max_condition 1000\)",
        StewartPlatform,
        **_joints(platform_joints=ref.base_joints, min_leg_length=0.4, max_leg_length=0.6),
    )
    # Each platform joint at the azimuth of its base joint (120k + s (60 - 45) = 120k + 15s): every leg lies
    # in a vertical plane through the axis, so a rotation about z changes no leg length (no torsional stiffness).
    msg = assert_raises(
        etzd.GeometryError,
        r"singular or near-singular \(condition number \S+ > max_condition 1000\)",
        StewartPlatform.symmetric,
        platform_half_angle_deg=45.0,
    )
    assert float(re.search(r"condition number (\S+) >", msg).group(1)) > 1e12


def test_max_condition_below_the_home_value():
    msg = assert_raises(
        etzd.GeometryError, r"condition number 6\.667 > max_condition 6\)", StewartPlatform.symmetric, max_condition=6.0
    )
    assert "near-singular" in msg


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        (dict(base_radius=-0.5), r"^base_radius: expected a positive finite number, got -0\.5"),
        (dict(platform_radius=float("inf")), r"^platform_radius: expected a positive finite number"),
        (dict(stroke=0.0), r"^stroke: expected a positive finite number, got 0\.0"),
        (dict(home_height=float("nan")), r"^home_height: expected a positive finite number, got nan"),
        (dict(stroke=0.8), r"^leg 1: stroke \[-.*\] m is not 0 < min < max"),
        (dict(base_half_angle_deg=0.0), r"^base_half_angle_deg: expected a number in \(0, 60\) deg \(legs would cross"),
        (dict(platform_half_angle_deg=75.0), r"^platform_half_angle_deg: expected a number in \(0, 60\) deg"),
        (dict(platform_half_angle_deg=-15.0), r"^platform_half_angle_deg: expected a number in \(0, 60\) deg"),
        (dict(base_half_angle_deg="15"), r"^base_half_angle_deg: expected a number in \(0, 60\) deg .*, got '15'"),
    ],
)
def test_bad_symmetric_parameters(kwargs, pattern):
    assert_raises(etzd.GeometryError, pattern, StewartPlatform.symmetric, **kwargs)


def test_error_hierarchy():
    for exc in (
        etzd.GeometryError,
        etzd.ConfigError,
        etzd.UnreachablePoseError,
        etzd.SingularityError,
        etzd.ForwardKinematicsError,
    ):
        assert issubclass(exc, etzd.EtzdError) and issubclass(exc, ValueError)


# --------------------------------------------------------------------------- TOML


def test_toml_round_trip_default(tmp_path, default):
    path = default.to_toml(tmp_path / "default.toml")
    assert path == tmp_path / "default.toml"
    assert [p.name for p in tmp_path.iterdir()] == ["default.toml"]  # no temporary file left behind
    assert StewartPlatform.from_toml(path) == default


def test_toml_round_trip_asymmetric(tmp_path):
    platform = asymmetric_platform()
    back = StewartPlatform.from_toml(platform.to_toml(tmp_path / "asym.toml"))
    assert back == platform
    assert back.name == 'Bob\'s "bench" hexapod'
    assert back.fk_max_iterations == 30 and isinstance(back.fk_max_iterations, int)
    np.testing.assert_array_equal(back.model, platform.model)


def test_toml_overwrites_an_existing_file(tmp_path, default):
    path = tmp_path / "p.toml"
    asymmetric_platform().to_toml(path)
    default.to_toml(path)
    assert StewartPlatform.from_toml(path) == default


def test_toml_symmetric_parameters(tmp_path, default):
    path = tmp_path / "sym.toml"
    path.write_text(
        '[platform]\nname = "default"\nbase_radius = 0.5\nplatform_radius = 0.3\n'
        "base_half_angle_deg = 15.0\nplatform_half_angle_deg = 15\nhome_height = 0.5\n",
        encoding="utf-8",
    )
    assert StewartPlatform.from_toml(path) == default
    path.write_text("base_radius = 0.6\nstroke = 0.1\nmax_condition = 50\n", encoding="utf-8")  # top-level keys
    expected = StewartPlatform.symmetric(base_radius=0.6, stroke=0.1, max_condition=50.0, name="custom")
    assert StewartPlatform.from_toml(str(path)) == expected


def test_toml_explicit_joints_with_stroke(tmp_path):
    ref = asymmetric_platform()
    rows = ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in ref.base_joints)
    plat = ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in ref.platform_joints)
    path = tmp_path / "explicit.toml"
    path.write_text(f"base_joints = [{rows}]\nplatform_joints = [{plat}]\nhome_height = 0.47\nstroke = 0.12\n")
    p = StewartPlatform.from_toml(path)
    np.testing.assert_array_equal(p.base_joints, ref.base_joints)
    np.testing.assert_allclose(p.max_leg_length - p.home_leg_lengths, 0.12, atol=1e-15)
    np.testing.assert_allclose(p.home_leg_lengths - p.min_leg_length, 0.12, atol=1e-15)


def _default_toml(tmp_path) -> str:
    return StewartPlatform.default().to_toml(tmp_path / "good.toml").read_text(encoding="utf-8")


def _replace_line(text: str, key: str, new: str | None) -> str:
    lines = [line for line in text.splitlines() if not line.startswith(f"{key} =")]
    assert len(lines) == len(text.splitlines()) - 1, key
    return "\n".join(lines + ([new] if new else [])) + "\n"


@pytest.mark.parametrize(
    ("edit", "pattern"),
    [
        (lambda t: t + "home_height 0.4\n", r"not valid TOML"),
        (lambda t: t.replace("[platform]", "[platform"), r"not valid TOML"),
        (lambda t: t + "base_radiuss = 0.5\n", r"unknown field 'base_radiuss'"),
        (
            lambda t: _replace_line(t, "base_joints", "base_joints = [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0]]"),
            r"base_joints: expected shape \(6, 3\), got \(2, 3\)",
        ),
        (
            lambda t: _replace_line(t, "base_joints", "base_joints = [0.5, 0.0, 0.0]"),
            r"base_joints: expected shape \(6, 3\), got \(3,\)",
        ),
        (
            lambda t: _replace_line(t, "platform_joints", "platform_joints = [[1, 2, 3], [1, 2]]"),
            r"platform_joints: expected numbers of shape \(6, 3\)",
        ),
        (
            lambda t: _replace_line(t, "home_height", 'home_height = "0.5"'),
            r"home_height: expected a positive finite number, got '0\.5'$",
        ),
        (
            lambda t: _replace_line(t, "max_leg_speed", 'max_leg_speed = "fast"'),
            r"max_leg_speed: expected a .*, got 'fast'$",
        ),
        (
            lambda t: _replace_line(t, "home_height", "home_height = [0.5]"),
            r"home_height: expected a .*, got \[0\.5\]$",
        ),
        (lambda t: _replace_line(t, "home_height", None), r"missing field 'home_height'"),
        (lambda t: _replace_line(t, "platform_joints", None), r"missing field 'platform_joints'"),
        (lambda t: _replace_line(t, "max_leg_length", None), r"missing field 'max_leg_length'"),
        (
            lambda t: _replace_line(t, "min_leg_length", "min_leg_length = [0.5, 0.5, 0.5, 0.5, 0.5]"),
            r"min_leg_length: expected a number or 6 numbers",
        ),
        (lambda t: t + "base_radius = 0.5\n", r"either base_joints/platform_joints or the symmetric parameters"),
        (lambda t: t + "stroke = 0.1\n", r"either stroke or min_leg_length/max_leg_length"),
        (
            lambda t: _replace_line(_replace_line(t, "min_leg_length", None), "max_leg_length", "stroke = [0.1, 0.2]"),
            r"stroke: expected a positive finite number",
        ),
        (lambda t: _replace_line(t, "fk_max_iterations", "fk_max_iterations = 2.5"), r"fk_max_iterations"),
        (lambda t: _replace_line(t, "max_condition", "max_condition = nan"), r"max_condition: expected a positive"),
        (
            lambda t: "[platform]\nbase_radius = 0.5\nmin_leg_length = 0.5\nmax_leg_length = 0.8\n",
            r"min_leg_length/max_leg_length need explicit base_joints/platform_joints",
        ),
        (lambda t: "[platform]\nbase_radius = -1.0\n", r"base_radius: expected a positive finite number"),
        (
            lambda t: "[platform]\nbase_radius = 'wide'\n",
            r"base_radius: expected a .*, got 'wide'$",
        ),
        (lambda t: "platform = 3\n", r"expected a table of platform fields"),
    ],
)
def test_malformed_toml_names_file_and_field(tmp_path, edit, pattern):
    path = tmp_path / "bad_platform.toml"
    path.write_text(edit(_default_toml(tmp_path)), encoding="utf-8")
    msg = assert_raises(etzd.ConfigError, pattern, StewartPlatform.from_toml, path)
    assert msg.startswith(f"{path}: ")


def test_missing_toml_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    assert_raises(etzd.ConfigError, rf"^{re.escape(str(path))}: cannot read", StewartPlatform.from_toml, path)


def test_from_dict_names_its_source():
    assert_raises(
        etzd.ConfigError,
        r"^cli --platform: unknown field 'colour'",
        StewartPlatform.from_dict,
        {"colour": "red"},
        source="cli --platform",
    )
    assert_raises(etzd.ConfigError, r"^<dict>: expected a table", StewartPlatform.from_dict, [1, 2])
