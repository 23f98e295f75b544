"""Tests of tishock.ablator (numpy only) on a synthetic MULTI-like profile table."""

import numpy as np
import pytest

from tishock import ablator as ab
from tishock import io
from tishock.commands import ablator as ablator_command

I_TABLE = np.array([0.1, 1, 2, 3, 4, 5, 6, 7, 8, 9]) * 1e12  # the paper's intensities
T_NS = np.linspace(0.0, 12.0, 1201)  # 0.01 ns
R0 = 125.0


def synthetic_arrival_ns(I):
    """Shock arrival at the interface: 2 ns at 6e12, earlier above, after the pulse at 1e11."""
    return 1.0 + (6e12 / I) ** 0.4


def synthetic_profile(t_ns, I):
    """A step at t_a rising in 0.1 ns, a 0.6 ns spike, unload to a 40 % plateau, a 2 ns release."""
    t_a, v_peak = synthetic_arrival_ns(I), 5.5 * (I / 6e12) ** (1.0 / 3.0)
    hold_end = max(t_a + 1.05, 5.3)
    return np.interp(t_ns, [t_a, t_a + 0.1, t_a + 0.7, t_a + 1.0, hold_end, hold_end + 2.0],
                     [0.0, v_peak, v_peak, 0.4 * v_peak, 0.4 * v_peak, 0.0])


@pytest.fixture(scope="module")
def table():
    return ab.ProfileTable(I_TABLE, T_NS, [synthetic_profile(T_NS, I) for I in I_TABLE],
                           metadata=("synthetic, tests/test_ablator.py",), source="synthetic")


def log_weight(I, lo, hi):
    return np.log(I / lo) / np.log(hi / lo)


# --------------------------------------------------------------------------------- interpolation


@pytest.mark.parametrize("method", ab.METHODS)
def test_table_profiles_returned_exactly(table, method):
    v = ab.interface_velocity_kms(table, T_NS[None, :], I_TABLE[:, None], method)
    assert v.shape == (10, 1201)
    np.testing.assert_array_equal(v, np.stack(table.v_kms))


def test_plain_stays_pointwise_between_neighbours(table):
    for lo, hi, v_lo, v_hi in zip(I_TABLE[:-1], I_TABLE[1:], table.v_kms[:-1], table.v_kms[1:]):
        for f in (0.13, 0.5, 0.91):
            v = ab.interface_velocity_kms(table, T_NS, lo * (hi / lo) ** f, "plain")
            assert np.all(v >= np.minimum(v_lo, v_hi) - 1e-12)
            assert np.all(v <= np.maximum(v_lo, v_hi) + 1e-12)


def test_arrival_stays_within_shifted_neighbours(table):
    t_a = ab.arrival_times_ns(table)
    for k in range(len(I_TABLE) - 1):
        for f in (0.13, 0.5, 0.91):
            I = I_TABLE[k] * (I_TABLE[k + 1] / I_TABLE[k]) ** f
            t_a_I = (1 - f) * t_a[k] + f * t_a[k + 1]
            lo_shifted = np.interp(T_NS - t_a_I + t_a[k], T_NS, table.v_kms[k])
            hi_shifted = np.interp(T_NS - t_a_I + t_a[k + 1], T_NS, table.v_kms[k + 1])
            v = ab.interface_velocity_kms(table, T_NS, I, "arrival")
            assert np.all(v >= np.minimum(lo_shifted, hi_shifted) - 1e-12)
            assert np.all(v <= np.maximum(lo_shifted, hi_shifted) + 1e-12)


def test_arrival_times_of_the_table(table):
    # 5 % of the peak is reached 0.005 ns after the knot t_a of the 0.1 ns linear rise (to within
    # the 0.01 ns sampling of the knot)
    np.testing.assert_allclose(ab.arrival_times_ns(table), synthetic_arrival_ns(I_TABLE) + 0.005, atol=1e-3)


def test_midpoint_has_one_sharp_jump_at_an_intermediate_arrival(table):
    lo, hi = 1e12, 2e12  # arrivals 3.05 and 2.55 ns: 0.5 ns apart, rise 0.1 ns
    t_a_lo, t_a_hi = synthetic_arrival_ns(lo) + 0.005, synthetic_arrival_ns(hi) + 0.005
    I_mid = np.sqrt(lo * hi)  # w = 1/2
    t = np.linspace(2.0, 3.5, 15001)
    arrival = ab.interface_velocity_kms(table, t, I_mid, "arrival")
    plain = ab.interface_velocity_kms(table, t, I_mid, "plain")

    def steep_fronts(v):  # separate runs of samples where the rise exceeds 10 km/s/ns
        steep = np.diff(v) / np.diff(t) > 10.0
        return int(np.sum(steep[1:] & ~steep[:-1]) + steep[0])

    assert steep_fronts(arrival) == 1
    assert steep_fronts(plain) == 2
    # one step: 10-90 % in the table's own 0.1 ns (x 0.8); two half steps: 10-90 % spans both
    rise = ab.arrival_time_ns(t, arrival, 0.9) - ab.arrival_time_ns(t, arrival, 0.1)
    rise_plain = ab.arrival_time_ns(t, plain, 0.9) - ab.arrival_time_ns(t, plain, 0.1)
    assert rise == pytest.approx(0.08, abs=0.002)
    assert rise_plain > 0.45
    assert ab.arrival_time_ns(t, arrival) == pytest.approx(0.5 * (t_a_lo + t_a_hi), abs=2e-3)


def test_arrival_moves_continuously_with_intensity(table):
    I = np.geomspace(1e12, 2e12, 41)
    jumps = {}
    for method in ab.METHODS:
        v = ab.interface_velocity_kms(table, T_NS[None, :], I[:, None], method)
        t_a = np.array([ab.arrival_time_ns(T_NS, row) for row in v])
        assert np.all(np.diff(t_a) <= 1e-12)  # earlier with more intensity
        jumps[method] = np.max(-np.diff(t_a))
    assert jumps["arrival"] < 0.02  # 0.5 ns over 40 steps: ~0.0125 each
    assert jumps["plain"] > 0.4  # the 5 % threshold snaps to the earlier neighbour


@pytest.mark.parametrize("method", ab.METHODS)
def test_below_the_table_goes_linearly_to_zero(table, method):
    assert np.all(ab.interface_velocity_kms(table, T_NS, 0.0, method) == 0.0)
    v = ab.interface_velocity_kms(table, T_NS, 0.25e11, method)
    np.testing.assert_allclose(v, 0.25 * table.v_kms[0], rtol=1e-15, atol=0)


def test_above_the_table_refused_unless_extrapolate(table):
    with pytest.raises(ValueError) as err:
        ab.interface_velocity_kms(table, T_NS, 1.2e13)
    assert "I_W_cm2=1.2e+13" in str(err.value)
    assert "[1e+11, 9e+12]" in str(err.value)
    assert "extrapolate=True" in str(err.value)
    for method in ab.METHODS:
        v = ab.interface_velocity_kms(table, T_NS, 1.2e13, method, extrapolate=True)
        np.testing.assert_allclose(v, (1.2e13 / 9e12) ** (1 / 3) * table.v_kms[-1], rtol=1e-12)


def test_bad_queries(table):
    with pytest.raises(ValueError, match="intensities must be finite and >= 0"):
        ab.interface_velocity_kms(table, T_NS, -1e12)
    with pytest.raises(ValueError, match="I_W_cm2=nan"):
        ab.interface_velocity_kms(table, T_NS, np.nan)
    with pytest.raises(ValueError, match="method='linear'; allowed: plain, arrival"):
        ab.interface_velocity_kms(table, T_NS, 1e12, "linear")


def test_broadcasting(table):
    v = ab.interface_velocity_kms(table, T_NS[:5, None, None], np.array([[1e12, 2.5e12]]))
    assert v.shape == (5, 1, 2)


# -------------------------------------------------------------------------------- spot and drive


def test_spot_intensity():
    I0 = 6e12
    assert ab.spot_intensity(0.0, I0) == I0
    assert ab.spot_intensity(R0, I0) == pytest.approx(I0 * np.exp(-1 / 8), rel=1e-14)
    assert ab.spot_intensity(-R0, I0) == pytest.approx(I0 * np.exp(-1 / 8), rel=1e-14)
    assert ab.spot_intensity(3 * R0, I0) < 1e-30 * I0
    assert ab.spot_intensity(40.0 + R0, I0, x_centre_um=40.0) == pytest.approx(I0 * np.exp(-1 / 8), rel=1e-14)


@pytest.mark.parametrize("method", ab.METHODS)
def test_piston_velocity_map(table, method):
    x = np.array([0.0, R0, 3 * R0])
    v = ab.piston_velocity_map(table, x, T_NS, 6e12, method)
    assert v.shape == (3, 1201)
    np.testing.assert_array_equal(v[0], table.v_kms[6])  # I(0) = 6e12 is in the table
    expect = ab.interface_velocity_kms(table, T_NS, 6e12 * np.exp(-1 / 8), method)
    np.testing.assert_allclose(v[1], expect, rtol=1e-12, atol=1e-14)
    assert np.max(np.abs(v[2])) < 1e-29


def test_lindl_pressure():
    P = ab.lindl_pressure_GPa(6e12)
    assert P == pytest.approx(201.54876915307563, rel=1e-9)  # 8.6 x 0.06^(2/3) x 0.51^(-2/3) x 0.93^(1/3) Mbar
    assert P == pytest.approx(200.0, rel=0.1)
    assert ab.lindl_pressure_GPa(1e14, wavelength_um=1.0, A_over_2Z=1.0) == pytest.approx(860.0, rel=1e-14)


# ----------------------------------------------------------------------------------------- files


def test_csv_and_npz_round_trips(table, tmp_path):
    for name in ("t.csv", "t.npz"):
        io.save_profiles(table, tmp_path / name)
        back = io.load_profiles(tmp_path / name)
        np.testing.assert_array_equal(back.I_W_cm2, table.I_W_cm2)
        for a, b in zip(back.t_ns + back.v_kms, table.t_ns + table.v_kms):
            np.testing.assert_array_equal(a, b)
        assert back.metadata == table.metadata
    assert (tmp_path / "t.csv").read_text().startswith("# synthetic, tests/test_ablator.py\nintensity_W_cm2,t_ns,v_kms\n")
    with np.load(tmp_path / "t.npz") as data:
        assert data["t_ns"].shape == (1201,) and data["v_kms"].shape == (10, 1201)


def test_round_trips_with_own_time_grids(tmp_path):
    t = [np.array([0.0, 1.0, 2.5]), np.array([0.0, 0.5, 1.0, 1.5, 4.0])]
    ragged = ab.ProfileTable([3e12, 1e12], t, [np.array([0.0, 2.0, 1.0]), np.array([0.0, 0.0, 1.0, 3.0, 0.5])])
    assert ragged.I_W_cm2.tolist() == [1e12, 3e12]  # sorted, profiles with them
    np.testing.assert_array_equal(ragged.t_ns[1], t[0])
    for name in ("r.csv", "r.npz"):
        io.save_profiles(ragged, tmp_path / name)
        back = io.load_profiles(tmp_path / name)
        for a, b in zip(back.t_ns + back.v_kms, ragged.t_ns + ragged.v_kms):
            np.testing.assert_array_equal(a, b)
    with np.load(tmp_path / "r.npz") as data:
        assert data["n_samples"].tolist() == [5, 3]


CSV_OK = "# a comment\nintensity_W_cm2,t_ns,v_kms\n1e12,0.0,0.0\n1e12,1.0,2.0\n2e12,0.0,0.0\n2e12,1.0,3.0\n"


def test_csv_reader_keeps_comments(tmp_path):
    path = tmp_path / "ok.csv"
    path.write_text(CSV_OK.replace("2e12,0.0,0.0\n", "# between\n2e12,0.0,0.0\n\n"))
    table = io.load_profiles(path)
    assert table.metadata == ("a comment", "between")
    np.testing.assert_array_equal(table.v_kms[1], [0.0, 3.0])


@pytest.mark.parametrize("text, expect", [
    (CSV_OK.replace("2e12,1.0,3.0", "2e12,0.0,3.0"),
     ["t_ns at CSV line 6", "t_ns=0.0 after t_ns=0.0", "strictly increasing", "intensity_W_cm2=2e+12"]),
    (CSV_OK.replace("2e12,1.0,3.0", "2e12,1.0,nan"), ["field v_kms at CSV line 6", "value nan", "finite"]),
    ("intensity_W_cm2,t_ns,v_kms\n1e12,0.0,0.0\n1e12,1.0,2.0\n",
     ["field intensity_W_cm2", "1 profile(s) (1e+12)", "at least two"]),
    (CSV_OK + "1e12,2.0,1.0\n", ["field intensity_W_cm2 at CSV line 7", "value 1e+12 appears twice", "CSV line 3"]),
    (CSV_OK.replace("2e12,1.0,3.0", "2e12,1.0"), ["CSV line 6", "2 field(s)", "intensity_W_cm2,t_ns,v_kms"]),
    (CSV_OK.replace("2e12,1.0,3.0", "2e12,1.0,fast"), ["CSV line 6", "field v_kms", "'fast' is not a number"]),
    (CSV_OK.replace("2e12", "-2e12"), ["field intensity_W_cm2 at CSV line 5", "value -2e+12", "> 0"]),
    (CSV_OK.replace("intensity_W_cm2,t_ns,v_kms", "I,t,v"), ["CSV line 2", "header 'I,t,v'", "must be"]),
])
def test_malformed_csv(tmp_path, text, expect):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        io.load_profiles(path)
    message = str(err.value)
    assert message.startswith(str(path))
    for part in expect:
        assert part in message


def _npz(path, **arrays):
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize("arrays, expect", [
    ({"intensity_W_cm2": [1e12, 1e12], "t_ns": [0.0, 1.0], "v_kms": [[0, 1], [0, 2]]},
     ["field intensity_W_cm2", "value 1e+12 appears twice", "row 0 and row 1", "distinct"]),
    ({"intensity_W_cm2": [1e12, 2e12], "t_ns": [[0.0, 1.0, 2.0]] * 2, "v_kms": [[0, 1], [0, 2]]},
     ["field t_ns has shape (2, 3)", "(2, 2) or (2,)"]),
    ({"intensity_W_cm2": [1e12, 2e12, 3e12], "t_ns": [0.0, 1.0], "v_kms": [[0, 1], [0, 2]]},
     ["field v_kms has shape (2, 2)", "n = 3"]),
    ({"intensity_W_cm2": [1e12, 2e12], "t_ns": [0.0, 2.0, 1.0], "v_kms": [[0, 1, 2], [0, 2, 2]]},
     ["field t_ns at row 0, column 2", "t_ns=1.0 after t_ns=2.0"]),
    ({"intensity_W_cm2": [1e12, np.nan], "t_ns": [0.0, 1.0], "v_kms": [[0, 1], [0, 2]]},
     ["field intensity_W_cm2 at row 1", "value nan"]),
    ({"intensity_W_cm2": [1e12, 2e12], "t_ns": [0.0, 1.0]}, ["field(s) ['v_kms'] missing"]),
])
def test_malformed_npz(tmp_path, arrays, expect):
    path = _npz(tmp_path / "bad.npz", **arrays)
    with pytest.raises(ValueError) as err:
        io.load_profiles(path)
    for part in [str(path)] + expect:
        assert part in str(err.value)


def test_malformed_arrays_and_suffix(tmp_path):
    with pytest.raises(ValueError, match=r"fields t_ns/v_kms have shapes \(3,\) and \(2,\)"):
        ab.ProfileTable([1e12, 2e12], [[0.0, 1.0, 2.0], [0.0, 1.0]], [[0.0, 1.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="3 intensities, 2 t_ns profiles, 2 v_kms profiles"):
        ab.ProfileTable([1e12, 2e12, 3e12], [[0.0, 1.0], [0.0, 1.0]], [[0.0, 1.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match=r"unknown suffix '\.txt'; allowed: \.csv, \.npz"):
        io.load_profiles(tmp_path / "table.txt")
    with pytest.raises(ValueError, match="max\\(v_kms\\)=0.0.*method='plain'"):
        ab.arrival_times_ns(ab.ProfileTable([1e12, 2e12], [0.0, 1.0], [[0.0, 0.0], [0.0, 1.0]]))


# ------------------------------------------------------------------------------- ring and plots


def test_ring_metrics_against_the_generator(table):
    """Late load and arrival at the periphery vs the synthetic truth v(t, I(x)) at the same x."""
    x = np.linspace(0.0, 315.0, 316)
    I = ab.spot_intensity(x, 3e12)
    truth = np.array([synthetic_profile(T_NS, i) for i in I])
    true_arrival, true_rise = ab._fronts_ns(T_NS, truth)
    metrics = {m: ab.ring_metrics(table, 3e12, m, x, T_NS) for m in ab.METHODS}
    in_table, below = I >= I_TABLE[0], I < I_TABLE[0]
    for m in metrics.values():
        assert m["t_release_ns"] == pytest.approx(7.05, abs=0.011)  # 3e12 is in the table: 5.3 + 2 ns release
        assert m["late_ring_um"] > 20 * m["late_centre_um"]  # the ring is there with both methods
        assert 190.0 < m["x_ring_um"] < 230.0
    np.testing.assert_array_equal(metrics["plain"]["late_um"][below], metrics["arrival"]["late_um"][below])
    arrival_error = {k: np.max(np.abs(m["arrival_ns"] - true_arrival)[in_table]) for k, m in metrics.items()}
    assert arrival_error["arrival"] < 0.4 < 2.0 < arrival_error["plain"]
    assert np.nanmax(true_rise) < 0.1
    assert metrics["arrival"]["max_rise_ns"] < 0.1 < 1.0 < metrics["plain"]["max_rise_ns"]


def test_plot_command_writes_pngs(table, tmp_path, capsys):
    path = tmp_path / "table.npz"
    io.save_profiles(table, path)
    assert ablator_command.main(["plot", str(path), str(tmp_path / "out"), "--I0", "6e12"]) == 0
    for name in ("profiles.png", "spot_map.png", "ring_comparison.png"):
        data = (tmp_path / "out" / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000
    printed = capsys.readouterr().out
    assert "plain:" in printed and "arrival:" in printed and "late displacement" in printed
