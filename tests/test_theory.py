"""Analytic checks of the lumped theory (docs/physics.md "Rectangular channel", "Front dynamics",
"Power-law fluid", "Washburn")."""
import numpy as np
import pytest

from frontrheo.errors import SetupError
from frontrheo.theory import (Channel, Tube, resistance_coefficients, aspect_factor, capillary_pressure, channel_resistance,
                              equivalent_tube_length, flow_factor, front_position, front_time, front_velocity,
                              integrate_front, pressure_drops, tube_resistance, washburn_channel)

TUBE = (Tube(0.01, 125e-6),)


@pytest.mark.parametrize("alpha, f", [(0.15, 0.90546), (0.30, 0.81094), (0.5, 0.68605), (1.0, 0.42173)])
def test_aspect_factor_values(alpha, f):
    assert aspect_factor(alpha) == pytest.approx(f, abs=1e-5)


def test_aspect_factor_matches_thesis_linear_form_for_thin_channels():
    for alpha in (0.15, 0.30):
        assert aspect_factor(alpha) == pytest.approx(1 - 0.63 * alpha, rel=1e-4)
    assert aspect_factor(1.0) / (1 - 0.63) == pytest.approx(1.14, abs=0.01)  # thesis form 12 % off


@pytest.mark.parametrize("b, values", [(150e-6, (3.93e9, 1.18e10, 1.96e10)), (300e-6, (5.48e8, 1.64e9, 2.74e9))])
def test_table_6_1_channel_resistance(b, values):
    r = channel_resistance(1e-3, np.array([1e-3, 3e-3, 5e-3]), Channel(b, 1e-3))
    np.testing.assert_allclose(r, values, rtol=5e-3)


def test_tube_resistance_poiseuille():
    assert tube_resistance(1e-3, TUBE) == pytest.approx(8e-3 * 0.01 / (np.pi * 125e-6**4))
    assert tube_resistance(1e-3, ()) == 0.0


def test_capillary_pressure_reference_values():
    ch = Channel(150e-6, 1e-3)
    assert capillary_pressure(0.072, np.radians(30), ch) == pytest.approx(956, abs=1)
    assert capillary_pressure(0.072, np.radians(110), ch) == pytest.approx(-378, abs=1)


def test_newtonian_closed_form_is_physics_md_form():
    ch, drive, eta, x0, t0 = Channel(300e-6, 1e-3), 450.0, 1.2e-3, 0.4e-3, 0.01
    b, w = ch.height, ch.width
    A = 8 * sum(t.length / (np.pi * t.radius**4) for t in TUBE)
    B = 12 / (w * b**3 * ch.f)
    t = np.linspace(t0, 0.5, 50)
    expected = (-A + np.sqrt((A + B * x0) ** 2 + 2 * B * drive * (t - t0) / (eta * b * w))) / B
    np.testing.assert_allclose(front_position(t, drive, eta, 1.0, ch, TUBE, x0, t0), expected, rtol=1e-12)


@pytest.mark.parametrize("n, K, tubes", [(1.0, 1e-3, TUBE), (0.6, 0.05, TUBE), (0.6, 0.05, ()), (1.4, 2e-4, TUBE)])
def test_closed_form_matches_numerical_ode(n, K, tubes):
    ch = Channel(150e-6, 1e-3)
    t = np.linspace(0.0, 0.4, 40)
    closed = front_position(t, 500.0, K, n, ch, tubes, x0=0.2e-3)
    numeric = integrate_front(t, 500.0, K, n, ch, tubes, x0=0.2e-3)
    np.testing.assert_allclose(closed, numeric, rtol=1e-7, atol=1e-12)


def test_power_law_without_tube_is_physics_md_form():
    ch, P, K, n = Channel(300e-6, 1e-3), 500.0, 0.1, 0.6
    t = np.linspace(0, 0.3, 20)
    # docs/physics.md's slit form; the channel carries φ(α, n) times the slit's flow: C → φ C
    C = ch.flow_factor(n) * n / (2 * n + 1) * (ch.height / 2) ** (1 + 1 / n) * (P / K) ** (1 / n)
    expected = ((n + 1) / n * C * t) ** (n / (n + 1))
    np.testing.assert_allclose(front_position(t, P, K, n, ch), expected, rtol=1e-10)


def test_equivalent_length_form_is_independent_of_viscosity():
    ch = Channel(150e-6, 1e-3)
    L = equivalent_tube_length(ch, TUBE)
    for eta in (1e-3, 5e-3):
        t = np.linspace(0, 1, 11)
        x = front_position(t, 400.0, eta, 1.0, ch, TUBE)
        np.testing.assert_allclose(x**2 + 2 * L * x, ch.f * ch.height**2 * 400.0 * t / (6 * eta), rtol=1e-9)


@pytest.mark.parametrize("tubes", [TUBE, ()])
def test_segment_mean_velocity_equals_midpoint_velocity(tubes):
    """Newtonian front: Δx/Δt over [x1, x2] equals v((x1 + x2)/2) exactly."""
    ch = Channel(150e-6, 1e-3)
    x1, x2 = np.array([1e-3, 2e-3, 5e-3]), np.array([2e-3, 3e-3, 6e-3])
    mean_v = (x2 - x1) / (front_time(x2, 500.0, 1e-3, 1.0, ch, tubes) - front_time(x1, 500.0, 1e-3, 1.0, ch, tubes))
    np.testing.assert_allclose(mean_v, front_velocity(0.5 * (x1 + x2), 500.0, 1e-3, 1.0, ch, tubes), rtol=1e-12)


def test_front_time_inverts_front_position():
    ch = Channel(300e-6, 1e-3)
    t = np.linspace(0.001, 0.2, 15)
    x = front_position(t, 300.0, 0.1, 0.6, ch, TUBE)
    np.testing.assert_allclose(front_time(x, 300.0, 0.1, 0.6, ch, TUBE), t, rtol=1e-9)


def test_washburn_channel_tends_to_parallel_plates():
    gamma, theta, eta, b = 0.0728, np.radians(40), 1e-3, 20e-6
    t = np.linspace(0, 0.1, 5)
    plates = np.sqrt(gamma * b * np.cos(theta) * t / (3 * eta))
    np.testing.assert_allclose(washburn_channel(t, gamma, theta, Channel(b, 1.0), eta), plates, rtol=1e-4)


@pytest.mark.parametrize("bad", [dict(height=-1e-4, width=1e-3), dict(height=0.0, width=1e-3),
                                 dict(height=1e-4, width=float("nan"))])
def test_impossible_geometry_is_rejected(bad):
    with pytest.raises(SetupError):
        Channel(**bad)


def test_non_positive_drive_is_rejected():
    with pytest.raises(SetupError, match="hold the liquid back"):
        front_position([0.1], -10.0, 1e-3, 1.0, Channel(150e-6, 1e-3))


@pytest.mark.parametrize("alpha_b, n", [(150e-6, 0.4), (300e-6, 0.6), (300e-6, 1.6)])
def test_channel_flow_is_the_duct_factor_times_the_slit_flow(alpha_b, n):
    """At the channel's pressure gradient G = ΔP_ch/x, Q = φ(α, n) Q_slit(G) (docs/physics.md
    "Power-law fluid": slit mean velocity n/(2n+1) (b/2)^(1+1/n) (G/K)^(1/n))."""
    ch, K, x = Channel(alpha_b, 1e-3), 0.08, 3e-3
    U = front_velocity(x, 400.0, K, n, ch, TUBE)
    _, dp_ch = pressure_drops(U, x, K, n, ch, TUBE)
    slit_u = n / (2 * n + 1) * (ch.height / 2) ** (1 + 1 / n) * (dp_ch / (K * x)) ** (1 / n)
    assert U == pytest.approx(flow_factor(ch.alpha, n) * slit_u, rel=1e-12)
    assert abs(U / slit_u - ch.f) > 0.01  # not the Newtonian factor


def test_newtonian_channel_coefficient_is_unchanged_bit_for_bit():
    for b in (150e-6, 300e-6):
        ch = Channel(b, 1e-3)
        assert resistance_coefficients(1.0, ch, TUBE)[1] == 3.0 * (2.0 / b) ** 2 / ch.f
        assert resistance_coefficients(1.0, ch, TUBE)[1] == pytest.approx(12 / (b**2 * ch.f), rel=1e-15)


def test_equivalent_tube_length_at_a_flow_index():
    ch = Channel(300e-6, 1e-3)
    tubes = (Tube(0.01, 250e-6),)
    for n in (0.5, 1.0):
        c_t, c_ch = resistance_coefficients(n, ch, tubes)
        assert equivalent_tube_length(ch, tubes, n) == pytest.approx(c_t / c_ch, rel=1e-15)
    assert equivalent_tube_length(ch, tubes, 0.5) != pytest.approx(equivalent_tube_length(ch, tubes), rel=0.01)


@pytest.mark.parametrize("flag", ["false", 0, None])
def test_a_channel_side_walls_other_than_a_boolean_is_refused(flag):
    """frontrheo.Channel(…, side_walls="false") must not pass as a channel with walls (f(α))."""
    with pytest.raises(SetupError, match="side_walls must be true or false"):
        Channel(300e-6, 1e-3, side_walls=flag)
