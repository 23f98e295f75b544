"""Issue 5: the built-in ablator profiles (the generator reproduces the shipped table, and the
6e12 W/cm^2 profile has the features the paper states)."""

import numpy as np
import pytest

from tishock import ablator, io
from tishock.ablator import SHIPPED_TABLE
from tishock.commands.ablator import GeneratorInputs, features, interface_history


def shipped():
    return io.load_profiles(SHIPPED_TABLE)


def test_shipped_table_records_its_inputs_and_the_paper_intensities():
    table = shipped()
    assert np.allclose(table.I_W_cm2, [1e11] + [k * 1e12 for k in range(1, 10)])
    text = "\n".join(table.metadata)
    for k, v in GeneratorInputs().flat().items():
        assert f"{k} = {v}" in text


@pytest.mark.parametrize("I_W_cm2", [1e11, 6e12])
def test_generator_reproduces_the_shipped_table(f64, I_W_cm2):
    """Same inputs, same numbers: the lowest intensity (its run is the cheapest) and 6e12 W/cm^2,
    the profile every validation runs on. The table was made on another machine; regenerated on
    this project's 2-core machine it differs by at most 1.8e-12 km/s (1e11) and 1.2e-10 km/s
    (6e12, relative 1.2e-10): the spread of another CPU's last digits through the ablator run.
    The bound, 1e-6 km/s and 1e-6 relative, is 1e4 times that spread and far below any physical
    difference (the 6e12 peak is 5.9 km/s). The drive was calibrated on the 1D column's 10 ns
    state and vanishing time (tishock/commands/ablator.py): this checks that the table is what
    its recorded inputs give, not that it is right."""
    table = shipped()
    t, v = interface_history(I_W_cm2)
    k = int(np.argmin(np.abs(table.I_W_cm2 - I_W_cm2)))
    print(f"{I_W_cm2:g}: max |dv| {np.abs(v - table.v_kms[k]).max():.2e} km/s")
    assert np.allclose(t, table.t_ns[k], atol=1e-9)
    assert np.allclose(v, table.v_kms[k], rtol=1e-6, atol=1e-6)


def test_the_6e12_profile_has_the_papers_features():
    """PHYSICS.md section 4: arrival ~2 ns, a jump above 5 km/s, unloading after ~1 ns to ~2 km/s,
    a hold of ~3 ns, then a gradual release; 1e11 arrives only after the 5 ns pulse."""
    table = shipped()
    k = int(np.argmin(np.abs(table.I_W_cm2 - 6e12)))
    f = features(table.t_ns[k], table.v_kms[k])
    print(f)
    assert 1.5 <= f.arrival_ns <= 2.5
    assert f.peak_kms > 5.0
    assert 0.5 <= f.unloaded_ns - f.arrival_ns <= 1.5
    assert 1.5 <= f.plateau_kms <= 2.5
    assert f.hold_end_ns - f.unloaded_ns >= 2.5
    assert f.plateau_kms > f.v_at_7ns_kms > f.v_at_9ns_kms > 0  # gradual release
    low = int(np.argmin(table.I_W_cm2))
    assert ablator.arrival_time_ns(table.t_ns[low], table.v_kms[low]) > 5.0
    # arrival earlier at higher intensity, for the whole table
    arrivals = ablator.arrival_times_ns(table)
    assert np.all(np.diff(arrivals[np.argsort(table.I_W_cm2)]) < 0)
