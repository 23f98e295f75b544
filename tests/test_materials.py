"""Materials from plain tables (a scene file's [scene.material]): every EoS kind of the one
registry, the generalized Mie-Grüneisen set included."""

import dataclasses

import pytest

from tishock import materials
from tishock.eos import GeneralizedMG


def test_a_generalized_mg_set_from_a_table_is_the_fitted_one():
    fitted = materials.get("diamond_gmg").eos
    table = {"name": "diamond", "eos": {"kind": "generalized_mg", **dataclasses.asdict(fitted)}}
    table["eos"]["a"] = list(fitted.a)  # as TOML gives it
    eos = materials.from_dict(table).eos
    assert isinstance(eos, GeneralizedMG) and eos == fitted
    assert float(eos.pressure(4.38, 1.5)) == float(fitted.pressure(4.38, 1.5))


def test_a_generalized_mg_base_takes_partial_changes():
    mat = materials.from_dict({"base": "diamond_gmg", "eos": {"gamma0c": 1.0}})
    base = materials.get("diamond_gmg")
    assert mat.eos.gamma0c == 1.0 and mat.eos.a == base.eos.a and mat.strength == base.strength
    # the cold curve is unchanged, and above it (e = 20 MJ/kg > e_c = 3.8 MJ/kg at rho = 4.38) a
    # larger Grüneisen parameter gives a higher thermal pressure
    assert float(mat.eos.cold(4.38)[0]) == float(base.eos.cold(4.38)[0])
    assert float(mat.eos.pressure(4.38, 20.0)) > float(base.eos.pressure(4.38, 20.0))


def test_a_broken_generalized_mg_set_names_the_condition():
    fitted = materials.get("diamond_gmg").eos
    with pytest.raises(ValueError, match="b0c"):
        materials.from_dict({"base": "diamond_gmg", "eos": {"b0c": fitted.b0c * 1.01}}, "scene.material")
