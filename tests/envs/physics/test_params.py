"""Parameter sets: sources and units, values of docs/model.md ("Parameter sets"), and bad input."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import yaml

from envs.physics import ParameterError, available_sets, load_params
from envs.physics.params import BATCHABLE, CONFIG_DIR, substeps_per_control


def load(name="gabriel", overrides=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return load_params(name, overrides)


def test_both_sets_ship_and_share_everything_but_the_cart_mass():
    assert {"gabriel", "energies2023"} <= set(available_sets())
    g, e = load("gabriel"), load("energies2023")
    assert g.cart.mass_kg == 1.4049
    assert e.cart.mass_kg == 0.9628
    dg, de = g.as_dict(), e.as_dict()
    differing = [f"{k}.{f}" for k in dg for f in dg[k] if dg[k][f] != de[k][f]]
    assert differing == ["cart.mass_kg"]


def test_every_value_has_unit_and_source():
    for name in ("gabriel", "energies2023"):
        p = load(name)
        groups = p.as_dict()
        n_fields = sum(len(v) for v in groups.values())
        assert len(p.sources) == n_fields
        assert all(s.strip() for s in p.sources.values())
    raw = yaml.safe_load((CONFIG_DIR / "gabriel.yaml").read_text())
    for group in ("cart", "uav", "aero", "levitation", "motor", "reaction"):
        for key, entry in raw[group].items():
            assert set(entry) == {"value", "unit", "source"}, (group, key)


def test_published_values_are_the_defaults():
    p = load("gabriel")
    assert p.environment.gravity_mps2 == 9.81
    assert p.environment.sea_level_density_kgpm3 == 1.225
    assert p.cart.inertia_kgm2 == ((0.02, 0, 0), (0, 0.0364, 0), (0, 0, 0.1491))
    assert p.uav.mass_kg == 1.5
    assert p.uav.inertia_kgm2[0][2] == 0.0002159
    assert (p.uav.wing_area_m2, p.uav.span_m, p.uav.chord_m) == (0.2961, 0.84, 0.3525)
    assert p.levitation.decay_length_m == 0.00272
    assert p.levitation.meissner_force_N == 155.7
    assert p.motor.force_limit_N == 60.0 and p.motor.peak_force_N == 180.0
    assert p.motor.vertical_stiffness_Npm == 6256.0
    assert p.aero.lift_coefficient_0 == 0.0168 and p.aero.lift_slope_prad == 2.908
    assert p.reaction.stiffness_Npm == 1e4
    assert p.numerics.dt_s == 0.002 and p.substeps == 10


def test_meissner_force_carries_the_unloaded_cart_at_h0():
    # derived value: F0 exp(-h0 / lambda) = m g within the printed precision
    p = load("gabriel")
    lift = p.levitation.meissner_force_N * math.exp(
        -p.motor.equilibrium_gap_m / p.levitation.decay_length_m)
    assert lift == pytest.approx(p.cart.mass_kg * p.environment.gravity_mps2, rel=3e-3)


def test_published_cart_inertia_warns_at_load():
    with pytest.warns(UserWarning, match="triangle inequality"):
        load_params("gabriel")


def test_unknown_set_name_names_the_allowed_sets():
    with pytest.raises(ParameterError, match=r"'gabriell'.*available sets.*'gabriel'"):
        load_params("gabriell")


def test_unknown_yaml_key_is_rejected(tmp_path):
    text = (CONFIG_DIR / "gabriel.yaml").read_text()
    bad = text.replace("  mass_kg: {value: 1.4049", "  mas_kg: {value: 1.4049", 1)
    f = tmp_path / "bad.yaml"
    f.write_text(bad)
    with pytest.raises(ParameterError, match=r"unknown parameter .*'mas_kg'.*mass_kg"):
        load_params(f)
    f.write_text(text + "\nextras: {}\n")
    with pytest.raises(ParameterError, match="unknown parameter.*'extras'"):
        load_params(f)


def test_unit_mismatch_and_missing_source_are_rejected(tmp_path):
    f = tmp_path / "x.yaml"
    f.write_text("base: gabriel\ncart:\n  mass_kg: {value: 1.0, unit: g, source: test}\n")
    with pytest.raises(ParameterError, match=r"cart.mass_kg: unit 'g'.*'kg'"):
        load_params(f)
    f.write_text("base: gabriel\ncart:\n  mass_kg: {value: 1.0, unit: kg, source: ''}\n")
    with pytest.raises(ParameterError, match="source must be given"):
        load_params(f)


def test_negative_mass_names_field_value_and_rule():
    with pytest.raises(ParameterError, match=r"cart.mass_kg = -1.0 is not allowed: must be > 0"):
        load("gabriel", {"cart.mass_kg": -1.0})
    with pytest.raises(ParameterError, match=r"uav.mass_kg.*copy 2 = -0.5.*must be > 0"):
        load("gabriel").batch(3, {"uav.mass_kg": np.array([1.5, 1.4, -0.5])})


def test_non_positive_dt_is_rejected():
    for dt in (0.0, -0.001, float("nan")):
        with pytest.raises(ParameterError, match=r"numerics.dt_s = .* is not allowed"):
            load("gabriel", {"numerics.dt_s": dt})


def test_control_period_must_be_whole_number_of_steps():
    with pytest.raises(ParameterError, match=r"control_period_s = 0.02 .*whole number.*try dt_s"):
        load("gabriel", {"numerics.dt_s": 0.003})
    assert substeps_per_control(0.0005, 0.02) == 40
    assert substeps_per_control(0.001, 0.02) == 20


def test_unknown_override_suggests_the_field():
    with pytest.raises(ParameterError, match=r"'mas_kg'.*Did you mean 'mass_kg'"):
        load("gabriel", {"cart.mas_kg": 1.0})
    with pytest.raises(ParameterError, match=r"unknown parameter 'carts'"):
        load("gabriel").batch(2, {"carts.mass_kg": 1.0})


def test_inertia_must_be_symmetric_positive_definite():
    with pytest.raises(ParameterError, match="positive definite"):
        load("gabriel", {"uav.inertia_kgm2": [[1, 0, 0], [0, -1, 0], [0, 0, 1]]})
    with pytest.raises(ParameterError, match="symmetric"):
        load("gabriel", {"uav.inertia_kgm2": [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]})


def test_per_copy_arrays_need_the_batch_shape():
    p = load("gabriel")
    with pytest.raises(ParameterError, match=r"shape \(2,\).*must be \(3,\)"):
        p.batch(3, {"uav.mass_kg": np.array([1.0, 2.0])})
    b = p.batch(3, {"uav.mass_kg": np.array([1.0, 2.0, 3.0]), "cart.mass_kg": 1.1})
    assert b.is_per_copy("uav.mass_kg") and not b.is_per_copy("cart.mass_kg")
    assert b.take(np.array([2]))["uav.mass_kg"].tolist() == [3.0]
    assert b.copy_params(1).uav.mass_kg == 2.0 and b.copy_params(1).cart.mass_kg == 1.1
    assert "uav.mass_kg" in BATCHABLE and "cart.inertia_kgm2" not in BATCHABLE


def test_parameter_sets_are_frozen():
    p = load("gabriel")
    with pytest.raises(AttributeError):
        p.cart.mass_kg = 2.0  # type: ignore[misc]
    q = p.replace({"cart.mass_kg": 2.0})
    assert p.cart.mass_kg == 1.4049 and q.cart.mass_kg == 2.0


def test_a_parameter_file_that_is_not_valid_yaml_names_its_line_and_column(tmp_path):
    bad = tmp_path / "typo.yaml"
    bad.write_text("cart:\n  mass_kg: {value: 5.0, unit: kg\n")
    with pytest.raises(ParameterError, match=rf"{bad}, line 3, column 1: not valid YAML"):
        load_params(bad)
