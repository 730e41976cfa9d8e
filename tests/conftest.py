"""Shared fixtures: the shipped default vehicle and controller, built from configs/."""

from pathlib import Path

import numpy as np
import pytest

from ivdc_bench.config import load_config
from ivdc_bench.controller.params import params_from_config as controller_params
from ivdc_bench.plant.vehicle import params_from_config as vehicle_params
from ivdc_bench.plant.vehicle import plant_roll_gradient, plant_understeer_gradient

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs"
#: The overrides that put a config extending fmvss126.yaml on the ideal hardware chain, with the setting
#: searched there (controllers/ivdc.yaml), and the instant tires (the bench before issue 30;
#: configs/fmvss126_ideal_chain.yaml): for the tests of the plant, the loop and its paths, whose numbers
#: and properties are the ideal bench's.
IDEAL_CHAIN = [f"controller={CONFIGS / 'controllers' / 'ivdc.yaml'}",
               f"controller.hardware={CONFIGS / 'hardware' / 'ideal.yaml'}",
               "vehicle.tire.relaxation_length_lateral_m=null", "vehicle.tire.relaxation_length_longitudinal_m=null"]


@pytest.fixture(scope="session")
def default_config():
    return load_config(CONFIGS / "fmvss126.yaml").config


@pytest.fixture(scope="session")
def ideal_chain_config():
    """The default config on the ideal hardware chain (:data:`IDEAL_CHAIN`)."""
    return load_config(CONFIGS / "fmvss126_ideal_chain.yaml").config


@pytest.fixture(scope="session")
def vehicle(default_config):
    return vehicle_params(default_config.vehicle)


@pytest.fixture
def controller_factory(default_config, vehicle):
    """The default controller's parameters for ``n`` runs; its reference takes the default plant's
    understeer gradient and its estimator the roll gradient, as the bench's runs do."""
    def make(n, mu=0.9, rho_override=np.nan, controller=None):
        return controller_params(controller or default_config.controller, mu, rho_override, n,
                                 plant_understeer_gradient(vehicle), plant_roll_gradient(vehicle))
    return make


@pytest.fixture(scope="session")
def fault_fmus(tmp_path_factory):
    """The toy plant and controller FMUs that fail on purpose (tests/fault_fmus.py), built once."""
    pytest.importorskip("pythonfmu")
    from tests.fault_fmus import build

    return build(tmp_path_factory.mktemp("fault_fmus"))
